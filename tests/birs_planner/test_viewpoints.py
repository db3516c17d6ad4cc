"""Where to stand to scan a room (birs_planner.planning.viewpoints), on synthetic rooms whose
answer is known."""
import numpy as np
import pytest

from birs_planner import bim
from birs_planner.grid.gridmap import FREE, OCCUPIED, GridMap
from birs_planner.planning.viewpoints import ViewpointParams, plan_viewpoints, visible_from

RES = 0.1


def room_grid(width_m, height_m, walls=(), glass=()):
    """A room of width x height metres inside a 1-cell concrete wall, with extra wall and glass
    boxes (x0, y0, x1, y1) inside; the room's footprint is its inner outline."""
    w, h = int(round(width_m / RES)) + 2, int(round(height_m / RES)) + 2
    occ = np.full((h, w), FREE, dtype=np.int8)
    classes = np.zeros((h, w), dtype=np.uint8)
    names = list(bim.MATERIAL_CLASSES)
    occ[[0, -1], :] = OCCUPIED
    occ[:, [0, -1]] = OCCUPIED
    classes[occ == OCCUPIED] = names.index("concrete")
    for boxes, cls in ((walls, "concrete"), (glass, "glass")):
        for x0, y0, x1, y1 in boxes:
            r0, r1, c0, c1 = (int(round(v / RES)) + 1 for v in (y0, y1, x0, x1))
            occ[r0:r1, c0:c1] = OCCUPIED
            classes[r0:r1, c0:c1] = names.index(cls)
    grid = GridMap(occ, RES, (-RES, -RES), classes)
    room = bim.Room(id="R", name="R", footprint=[(0, 0), (width_m, 0), (width_m, height_m), (0, height_m)])
    return grid, room


def test_one_spot_sees_an_empty_room():
    grid, room = room_grid(6.0, 5.0)
    plan = plan_viewpoints(grid, room, entry=(0.5, 0.5))
    assert len(plan.viewpoints) == 1 and plan.predicted > 0.99 and plan.reason == ""
    assert plan.floor_cells == 60 * 50


def test_a_wall_across_the_room_takes_a_spot_on_each_side_and_glass_does_not():
    # a 10 x 4 m room cut at x = 5 by a wall with a 1 m gap at the north end
    wall = [(4.9, 0.0, 5.1, 3.0)]
    grid, room = room_grid(10.0, 4.0, walls=wall)
    plan = plan_viewpoints(grid, room, entry=(0.5, 2.0), params=ViewpointParams(target=0.95))
    assert len(plan.viewpoints) == 2 and plan.predicted >= 0.95
    assert plan.viewpoints[0][0] < 5.0 < plan.viewpoints[1][0]  # the west half first, from the west entry
    grid, room = room_grid(10.0, 4.0, glass=wall)  # the same partition in glass: the lidar sees through
    plan = plan_viewpoints(grid, room, entry=(0.5, 2.0), params=ViewpointParams(target=0.95))
    assert len(plan.viewpoints) == 1 and plan.predicted >= 0.95
    blind = plan_viewpoints(grid, room, entry=(0.5, 2.0), params=ViewpointParams(target=0.95, transparent=()))
    assert len(blind.viewpoints) == 2


def test_a_long_corridor_needs_a_spot_per_lidar_range_visited_from_the_entry_end():
    grid, room = room_grid(20.0, 2.0)
    plan = plan_viewpoints(grid, room, entry=(0.0, 1.0), params=ViewpointParams(lidar_range=4.0, target=0.95))
    assert 3 <= len(plan.viewpoints) <= 4 and plan.predicted >= 0.95
    xs = [x for x, _ in plan.viewpoints]
    assert xs == sorted(xs)  # nearest first from the west end: west to east


def test_what_furniture_hides_is_reported_when_the_spots_run_out():
    # a closed box in the middle hides its far side from a single spot
    grid, room = room_grid(8.0, 8.0, walls=[(2.0, 3.5, 6.0, 4.5)])
    plan = plan_viewpoints(grid, room, entry=(4.0, 0.5), params=ViewpointParams(target=0.99, max_viewpoints=1))
    assert len(plan.viewpoints) == 1 and plan.predicted < 0.99
    assert "visible from 1 spot(s)" in plan.reason
    assert plan_viewpoints(grid, room, entry=(4.0, 0.5), params=ViewpointParams(target=0.95)).predicted >= 0.95


def test_visibility_stops_at_the_first_wall_and_at_the_range():
    block = np.zeros((21, 21), dtype=bool)
    block[:, 15] = True  # a wall east of the spot
    seen = visible_from(block, 10, 10, radius_cells=8, rays=360)
    assert seen[10, 15] and not seen[10, 16]  # the wall is seen, not what is behind it
    assert seen[10, 4] and not seen[10, 1]  # 6 cells west within range, 9 beyond it
    with pytest.raises(ValueError, match="target"):
        ViewpointParams(target=0.0)


def test_predicted_coverage_of_given_spots_matches_the_plans_own():
    from birs_planner.planning.viewpoints import predicted_coverage
    grid, room = room_grid(10.0, 4.0, walls=[(4.9, 0.0, 5.1, 3.0)])
    west_only = predicted_coverage(grid, room, [(2.5, 2.0)])
    assert 0.45 < west_only < 0.65  # the west half and what the gap shows of the east
    plan = plan_viewpoints(grid, room, entry=(0.5, 2.0), params=ViewpointParams(target=0.95))
    assert predicted_coverage(grid, room, plan.viewpoints) == pytest.approx(plan.predicted)
