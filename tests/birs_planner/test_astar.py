"""A* on the costmap: optimal against networkx on small grids, clear failures, glass kept at bay."""
import math
import os

import networkx as nx
import numpy as np
import pytest

from birs_planner.grid import gridmap
from birs_planner.navigation.astar import MOVES, AStar, CostParams, Costmap, PathError
from birs_planner.navigation.follower import FollowerParams, ProgressWatch, PurePursuit, wrap_angle


def random_grid(seed, size=40, density=0.25):
    rng = np.random.default_rng(seed)
    occ = np.where(rng.random((size, size)) < density, 100, 0).astype(np.int8)
    occ[:2, :2] = 0
    occ[-2:, -2:] = 0
    return gridmap.GridMap(occ, 0.1, (0.0, 0.0))


def networkx_cost(costmap):
    """The same graph as AStar builds, for reference: same step costs, no corner cutting."""
    g = nx.DiGraph()
    h, w = costmap.lethal.shape
    ok = ~costmap.lethal
    f = costmap.factor
    for r in range(h):
        for c in range(w):
            if not ok[r, c]:
                continue
            for dr, dc, length in MOVES:
                rr, cc = r + dr, c + dc
                if not (0 <= rr < h and 0 <= cc < w) or not ok[rr, cc]:
                    continue
                if dr and dc and not (ok[r + dr, c] and ok[r, c + dc]):
                    continue
                g.add_edge((c, r), (cc, rr), weight=length * 0.5 * (f[r, c] + f[rr, cc]))
    return g


PARAMS = CostParams(robot_radius=0.0, inflation_radius=0.3, wall_cost=2.0, glass_radius=0.0)


@pytest.mark.parametrize("landmarks", [0, 4])
@pytest.mark.parametrize("seed", range(6))
def test_astar_cost_is_optimal_against_networkx(seed, landmarks):
    grid = random_grid(seed)
    cm = Costmap(grid, PARAMS)
    planner = AStar(cm, landmarks=landmarks)
    g = networkx_cost(cm)
    start, goal = (0.05, 0.05), (3.95, 3.95)
    s, t = (0, 0), (39, 39)
    try:
        expected = nx.dijkstra_path_length(g, s, t)
    except nx.NetworkXNoPath:
        with pytest.raises(PathError, match="unreachable"):
            planner.plan(start, goal)
        return
    path = planner.plan(start, goal)
    assert path.cost == pytest.approx(expected * grid.resolution, rel=1e-9)
    assert path.cells[0] == s and path.cells[-1] == t
    for (c0, r0), (c1, r1) in zip(path.cells, path.cells[1:]):
        assert max(abs(c1 - c0), abs(r1 - r0)) == 1 and not cm.lethal[r1, c1]


def corridor(glass=False):
    """A 6 m x 2 m corridor (0.05 m cells) walled top and bottom; the top wall may be glass."""
    occ = np.zeros((40, 120), dtype=np.int8)
    occ[0, :] = occ[-1, :] = 100
    classes = np.zeros_like(occ, dtype=np.uint8)
    classes[0, :] = 1
    classes[-1, :] = 3 if glass else 1
    return gridmap.GridMap(occ, 0.05, (0.0, 0.0), classes)


def mean_y(path):
    return float(np.mean([p[1] for p in path.points[5:-5]]))


def test_path_keeps_further_from_glass_than_from_concrete():
    start, goal = (0.3, 1.0), (5.7, 1.0)
    plain = AStar(Costmap(corridor(False))).plan(start, goal)
    glassy = AStar(Costmap(corridor(True))).plan(start, goal)
    assert abs(mean_y(plain) - 1.0) < 0.05  # centred between two concrete walls
    assert mean_y(glassy) < mean_y(plain) - 0.1  # pushed away from the glass wall at the top


def test_robot_radius_inflation_blocks_narrow_gaps():
    occ = np.zeros((40, 40), dtype=np.int8)
    occ[:, 20] = 100
    occ[18:22, 20] = 0  # a 0.2 m gap: too narrow for a 0.34 m radius robot
    grid = gridmap.GridMap(occ, 0.05, (0.0, 0.0))
    with pytest.raises(PathError, match="unreachable"):
        AStar(Costmap(grid)).plan((0.3, 1.0), (1.7, 1.0))
    assert AStar(Costmap(grid, CostParams(robot_radius=0.05))).plan((0.3, 1.0), (1.7, 1.0)).length > 1.3


def test_goal_failures_are_clear():
    grid = corridor()
    planner = AStar(Costmap(grid))
    with pytest.raises(PathError, match="occupied"):
        planner.plan((1.0, 1.0), (3.0, 0.02))
    with pytest.raises(PathError, match="too close to an obstacle"):
        planner.plan((1.0, 1.0), (3.0, 0.15))
    with pytest.raises(PathError, match="outside the map"):
        planner.plan((1.0, 1.0), (30.0, 1.0))
    with pytest.raises(PathError, match="finite"):
        planner.plan((1.0, math.nan), (3.0, 1.0))
    # a goal tolerance lets a goal near the wall snap to the nearest safe cell
    assert planner.plan((1.0, 1.0), (3.0, 0.15), goal_tolerance_m=0.5).points[-1][1] > 0.3


def test_start_against_a_wall_escapes():
    planner = AStar(Costmap(corridor()))
    path = planner.plan((1.0, 0.12), (4.0, 1.0))
    assert path.points[0] == (1.0, 0.12) and path.length > 3.0


def test_astar_on_the_sample_building(sample_building):
    from birs_planner.grid import rasterize as bim_grid
    planner = AStar(Costmap(bim_grid.rasterize(sample_building)))
    path = planner.plan((2.0, 15.0), (60.0, 15.0))
    assert 70 < path.length < 90  # through D01/S1/S2/D03 or the north corridor
    cm = planner.costmap
    col, row = cm.grid.world_to_cell(np.array([p[0] for p in path.points]), np.array([p[1] for p in path.points]))
    assert not cm.lethal[row[1:], col[1:]].any()


def test_edges_match_the_searched_graph_and_concurrent_plans_agree():
    """edges() is the graph the kernel searches (networkx on it gives the same cost), and plans
    from several threads at once (the kernel runs without the GIL) all return that cost."""
    import threading
    grid = random_grid(7, size=60, density=0.2)
    planner = AStar(Costmap(grid, PARAMS))
    rows, cols, costs = planner.edges()
    g = nx.DiGraph()
    g.add_weighted_edges_from(zip(rows.tolist(), cols.tolist(), costs.tolist()))
    expected = nx.dijkstra_path_length(g, 0, 60 * 60 - 1) * grid.resolution
    results = []

    def plan():
        results.append(planner.plan((0.05, 0.05), (5.95, 5.95)).cost)
    threads = [threading.Thread(target=plan) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == pytest.approx([expected] * 4, rel=1e-9)


def maze_grid(size=120):
    """Rooms behind walls with one door each: the octile bound is weak, landmarks are not."""
    occ = np.zeros((size, size), dtype=np.int8)
    for k in range(20, size, 20):
        occ[k, :] = 100
        occ[:, k] = 100
        for d in range(10, size, 20):
            occ[k, (d + k) % size] = 0  # one door per room side, staggered
            occ[(d + 3 * k) % size, k] = 0
    return gridmap.GridMap(occ, 0.1, (0.0, 0.0))


def test_landmarks_cut_the_search_and_keep_the_optimum():
    cm = Costmap(maze_grid(), PARAMS)
    plain, alt = AStar(cm), AStar(cm, landmarks=2)
    assert alt.landmark_dist.dtype == np.float32 and alt.landmark_dist.shape == (2, cm.factor.size)
    rows, cols, costs = plain.edges()
    g = nx.DiGraph()
    g.add_weighted_edges_from(zip(rows.tolist(), cols.tolist(), costs.tolist()))
    for start, goal in [((0.05, 0.05), (11.95, 11.95)), ((11.95, 0.05), (0.05, 11.95)), ((5.0, 6.0), (9.0, 1.0))]:
        a, b = plain.plan(start, goal), alt.plan(start, goal)
        s, t = (int(start[1] / 0.1) * 120 + int(start[0] / 0.1)), (int(goal[1] / 0.1) * 120 + int(goal[0] / 0.1))
        assert b.cost == pytest.approx(a.cost, rel=1e-9)
        assert b.cost == pytest.approx(nx.dijkstra_path_length(g, s, t) * 0.1, rel=1e-9)
        assert b.expanded < a.expanded
    corner = plain.plan((0.05, 0.05), (11.95, 11.95)).expanded
    assert alt.plan((0.05, 0.05), (11.95, 11.95)).expanded < corner / 3


def test_landmarks_are_adopted_only_by_a_costmap_no_cheaper_anywhere():
    grid = maze_grid()
    bim = AStar(Costmap(grid, PARAMS), landmarks=2)
    more = grid.copy()
    more.occupancy = grid.occupancy.copy()
    more.occupancy[50:53, 50:53] = 100  # a scanned obstacle: costs only rise
    fewer = grid.copy()
    fewer.occupancy = grid.occupancy.copy()
    fewer.occupancy[20, :] = 0  # a wall the scans did not find: some ways get cheaper
    merged, opened = AStar(Costmap(more, PARAMS)), AStar(Costmap(fewer, PARAMS))
    assert merged.adopt_landmarks(bim) and merged.landmark_dist is bim.landmark_dist
    assert not opened.adopt_landmarks(bim) and opened.landmark_dist is None
    reference = AStar(Costmap(more, PARAMS)).plan((0.05, 0.05), (11.95, 11.95))
    assert merged.plan((0.05, 0.05), (11.95, 11.95)).cost == pytest.approx(reference.cost, rel=1e-9)


def test_costmap_and_landmarks_are_cached_by_content(tmp_path):
    grid = maze_grid()
    built = AStar(Costmap(grid, PARAMS, cache_dir=tmp_path), landmarks=2, cache_dir=tmp_path)
    names = sorted(p.name.split("_")[0] + "_" + p.name.split("_")[1] for p in tmp_path.iterdir())
    assert names == ["astar_landmarks", "costmap_v1"]
    loaded_cm = Costmap(grid, PARAMS, cache_dir=tmp_path)
    assert isinstance(loaded_cm.factor.base, np.memmap) or isinstance(loaded_cm.factor, np.memmap)
    np.testing.assert_array_equal(loaded_cm.factor, Costmap(grid, PARAMS).factor)
    np.testing.assert_array_equal(loaded_cm.lethal, built.costmap.lethal)
    loaded = AStar(loaded_cm, landmarks=2, cache_dir=tmp_path)
    np.testing.assert_array_equal(loaded.landmark_dist, built.landmark_dist)
    assert loaded.plan((0.05, 0.05), (11.95, 11.95)).cost == built.plan((0.05, 0.05), (11.95, 11.95)).cost
    # another grid or other cost parameters: other entries
    other = grid.copy()
    other.occupancy = grid.occupancy.copy()
    other.occupancy[5, 5] = 100
    assert Costmap(other, PARAMS, cache_dir=tmp_path).key != loaded_cm.key
    assert Costmap(grid, CostParams(), cache_dir=tmp_path).key != loaded_cm.key
    assert len(list(tmp_path.glob("costmap_v1_*.npy"))) == 3
    # a damaged entry is rebuilt, not trusted (replaced, as the cache does: loaded_cm maps the old one)
    (tmp_path / "damaged").write_bytes(b"garbage")
    os.replace(tmp_path / "damaged", tmp_path / f"costmap_v1_{loaded_cm.key}.npy")
    np.testing.assert_array_equal(Costmap(grid, PARAMS, cache_dir=tmp_path).factor, loaded_cm.factor)


def test_an_updated_costmap_equals_a_full_build():
    """Costmap.updated recomputes only around the changed cells (a merged map a few scans on)."""
    grid = corridor(glass=True)
    grid.occupancy = grid.occupancy.copy()
    grid.occupancy[:, 60] = 100  # a wall across, with a door
    grid.occupancy[15:25, 60] = 0
    base = Costmap(grid)
    rng = np.random.default_rng(2)
    for trial in range(4):
        changed = grid.copy()
        changed.occupancy = grid.occupancy.copy()
        r, c = rng.integers(0, 40), rng.integers(0, 120)
        changed.occupancy[r:r + 3, c:c + 2] = 100 if trial % 2 == 0 else 0  # a new obstacle, or a wall gone
        changed.occupancy[20, 60] = 100 if trial == 3 else 0  # the door closing
        full, incremental = Costmap(changed), base.updated(changed)
        np.testing.assert_array_equal(incremental.factor, full.factor)
        np.testing.assert_array_equal(incremental.lethal, full.lethal)
        assert incremental.grid is changed
        # no distance layer of its own: clearance() gives the full build's distances, for the
        # whole grid and for a few cells (computed in their window only)
        assert incremental.d_obstacle is None or incremental.factor is base.factor  # (unless unchanged)
        rows, cols = np.indices(full.factor.shape).reshape(2, -1)
        np.testing.assert_array_equal(incremental.clearance(rows, cols), full.d_obstacle.ravel())
        pick = rng.integers(0, rows.size, 5)
        np.testing.assert_array_equal(incremental.clearance(rows[pick], cols[pick]), full.d_obstacle.ravel()[pick])
        # and an update of an update (the follower's chain) still equals a full build
        again = changed.copy()
        again.occupancy = changed.occupancy.copy()
        again.occupancy[2:4, 100:103] = 100
        np.testing.assert_array_equal(incremental.updated(again).factor, Costmap(again).factor)
    np.testing.assert_array_equal(base.factor, Costmap(grid).factor)  # the old one is untouched
    same = base.updated(grid.copy())
    assert same.factor is base.factor  # nothing changed: the layers are shared
    other = gridmap.GridMap(np.zeros((10, 10), np.int8), 0.05, (0.0, 0.0))
    np.testing.assert_array_equal(base.updated(other).factor, Costmap(other).factor)  # another shape: built anew


def test_missing_kernel_is_reported_clearly(monkeypatch, tmp_path):
    from birs_planner.navigation import astar
    monkeypatch.setattr(astar, "_KERNEL_NAME", "libbirs_astar_missing.so")
    monkeypatch.setenv("BIRS_ASTAR_LIB", str(tmp_path / "nope.so"))
    with pytest.raises(RuntimeError, match="kernel libbirs_astar_missing.so not found.*nope.so.*make setup"):
        AStar(Costmap(corridor()))


# -- the controller ----------------------------------------------------------------------------------
def drive(points, start, params=FollowerParams(), goal_yaw=None, steps=3000, dt=0.05):
    x, y, yaw = start
    ctl = PurePursuit(points, params, goal_yaw=goal_yaw)
    for _ in range(steps):
        v, w, done = ctl.command(x, y, yaw, dt)
        assert abs(v) <= params.max_vel_x + 1e-9 and abs(w) <= params.max_vel_theta + 1e-9
        if done:
            return x, y, yaw, True
        x += v * math.cos(yaw) * dt
        y += v * math.sin(yaw) * dt
        yaw += w * dt
    return x, y, yaw, False


def test_pure_pursuit_reaches_goal_within_tolerance():
    pts = [(i * 0.1, 0.5 * math.sin(i * 0.05)) for i in range(100)]
    x, y, _, done = drive(pts, (0.0, 0.0, math.pi))  # starts facing backwards: turns in place
    assert done and math.hypot(x - pts[-1][0], y - pts[-1][1]) <= FollowerParams().xy_goal_tolerance


def test_pure_pursuit_aligns_final_heading():
    _, _, yaw, done = drive([(0, 0), (2, 0)], (0, 0, 0), goal_yaw=math.pi / 2)
    assert done and abs(wrap_angle(yaw - math.pi / 2)) <= FollowerParams().yaw_goal_tolerance


def test_acceleration_is_limited():
    p = FollowerParams(acc_lim_x=1.0)
    ctl = PurePursuit([(0, 0), (10, 0)], p)
    v, _, _ = ctl.command(0, 0, 0, 0.1)
    assert v <= 0.1 + 1e-9


def test_bad_follower_params():
    with pytest.raises(ValueError, match="max_vel_x"):
        FollowerParams(max_vel_x=-1.0)
    with pytest.raises(ValueError, match="cruise_vel_x"):
        FollowerParams(cruise_vel_x=3.0)


def test_progress_watch_detects_stuck():
    w = ProgressWatch(timeout=2.0)
    assert not w.update(10.0, 0.0)
    assert not w.update(9.0, 1.0)
    assert not w.update(8.98, 2.5)
    assert w.update(8.97, 3.5)


def test_backup_is_clear_only_when_the_way_behind_is_free():
    from birs_planner.navigation.follower import backup_is_clear
    cm = Costmap(corridor())  # 6 m x 2 m, walls at y = 0 and y = 2
    assert backup_is_clear(cm, (3.0, 1.0, 0.0), 0.3, 0.215)  # facing east mid-corridor
    assert not backup_is_clear(cm, (3.0, 1.0, math.pi / 2), 0.8, 0.215)  # backing south into the wall
    assert not backup_is_clear(cm, (0.2, 1.0, 0.0), 0.3, 0.215)  # would leave the map


def test_a_room_whose_centre_holds_a_table_is_reached_at_its_nearest_free_point(sample_building):
    """SALLE POLYVALENTE's centre (45, 21) is under TABLE04 (found by bench/soak.py: the goal
    "is occupied" and the patrol failed there)."""
    from birs_planner.grid.rasterize import rasterize
    planner = AStar(Costmap(rasterize(sample_building, resolution=0.05)))
    room = sample_building.room("M106")
    centre = (45.0, 21.0)
    with pytest.raises(PathError, match="occupied"):
        planner.plan((40.0, 18.0), centre)
    in_room = lambda x, y: room.contains(x, y)  # noqa: E731
    x, y = planner.free_point_near(centre, 3.0, in_room)
    assert room.contains(x, y) and 0.3 < math.hypot(x - 45.0, y - 21.0) < 1.5
    assert planner.plan((40.0, 18.0), (x, y)).cost > 0
    assert planner.free_point_near((40.0, 18.0), 3.0, in_room) == (40.0, 18.0)  # a free point is itself
    assert planner.free_point_near(centre, 3.0, lambda x, y: False) is None


@pytest.mark.parametrize("shape, density", [((40, 31), 0.01), ((1, 50), 0.05), ((60, 1), 0.05), ((120, 90), 0.2)])
def test_bounded_distance_is_scipys_transform_clipped_at_the_bound(shape, density):
    from scipy.ndimage import distance_transform_edt
    from birs_planner.navigation.astar import bounded_distance
    rng = np.random.default_rng(5)
    blocked = rng.random(shape) < density
    blocked[shape[0] // 3:shape[0] // 2] = False  # rows with no obstacle at all
    blocked.flat[0] = True
    exact = distance_transform_edt(~blocked)
    for bound in (0.0, 1.0, 2.5, 6.0, 100.0):
        d = bounded_distance(blocked, bound)
        assert d.dtype == np.float32
        np.testing.assert_array_equal(d, np.minimum(exact, bound).astype(np.float32))
    assert (bounded_distance(np.zeros((5, 4), dtype=bool), 3.0) == 3.0).all()
    assert (bounded_distance(np.ones((3, 3), dtype=bool), 3.0) == 0.0).all()
