"""jackal_sim2d lidar and world: exact ranges against the BIM geometry, glass is invisible."""
import math

import numpy as np
import pytest

from jackal_sim2d import config, world
from jackal_sim2d.simulation import Simulation

GLASS_FACE_Y = 29.95  # curtain wall y = 30, 0.1 m thick
BEHIND_GLASS_FACE_Y = 31.0  # south face of the box the YAML below puts behind the glass


def make_sim(building, obstacles=(), anchors=(), **params):
    cfg, unused = config.from_params(params)
    assert not unused
    return Simulation(building, cfg, anchors, obstacles)


def beam(sim, angle):
    """Index of the beam closest to ``angle`` (rad, laser frame)."""
    diff = np.angle(np.exp(1j * (sim.lidar.angles - angle)))
    return int(np.argmin(np.abs(diff)))


@pytest.fixture
def box_behind_glass(tmp_path):
    path = tmp_path / "obstacles.yaml"
    path.write_text("obstacles:\n"
                    "  - {name: shed, x: 30.0, y: 31.5, size_x: 10.0, size_y: 1.0, height: 2.0, material: concrete}\n")
    return config.load_obstacles(str(path))


def test_a_beam_at_the_curtain_wall_passes_the_glass_and_returns_the_box_behind(sample_building, box_behind_glass):
    with make_sim(sample_building, box_behind_glass, x=30.0, y=28.0, yaw=0.0) as sim:
        ranges = sim.lidar.scan(sim.true_pose)
        north = ranges[beam(sim, math.pi / 2)]
        assert north == pytest.approx(BEHIND_GLASS_FACE_Y - 28.0, abs=4 * 0.01)  # 3.0 m, not 1.95 m
        true, bodies = sim.lidar.cast(sim.true_pose)
        assert sim.world.material_of(int(bodies[beam(sim, math.pi / 2)])) == "concrete"


def test_without_anything_behind_the_glass_the_beam_has_no_return(sample_building):
    with make_sim(sample_building, x=30.0, y=28.0) as sim:
        assert sim.lidar.scan(sim.true_pose)[beam(sim, math.pi / 2)] == np.inf


def test_the_glass_still_stops_the_robot(sample_building):
    with make_sim(sample_building, x=30.0, y=28.0, yaw=math.pi / 2, cmd_vel_timeout=0.0) as sim:
        sim.drive(1.0, 0.0, 4.0)
        front = sim.true_pose[1] + sim.config.robot.length / 2
        assert GLASS_FACE_Y - 0.02 < front < GLASS_FACE_Y


def test_a_beam_at_concrete_stops_at_the_wall_face(sample_building):
    # Laser at x = 2.12 in corridor W; the wall x = 4 has its west face at 3.9, the walls
    # y = 0 and y = 30 their inner faces at 0.1 and 29.9.
    with make_sim(sample_building, x=2.0, y=15.0) as sim:
        true = sim.lidar.true_ranges(sim.true_pose)
        assert true[beam(sim, 0.0)] == pytest.approx(3.9 - 2.12, abs=1e-6)
        assert true[beam(sim, math.pi / 2)] == pytest.approx(29.9 - 15.0, abs=1e-6)
        assert true[beam(sim, -math.pi / 2)] == pytest.approx(15.0 - 0.1, abs=1e-6)
        measured = sim.lidar.scan(sim.true_pose)
        assert measured[beam(sim, 0.0)] == pytest.approx(1.78, abs=4 * 0.01)


def test_ranges_follow_the_robot_heading(sample_building):
    # Facing north in corridor W the laser sits at y = 15.12; the beam at +90 deg looks west.
    with make_sim(sample_building, x=2.0, y=15.0, yaw=math.pi / 2) as sim:
        true = sim.lidar.true_ranges(sim.true_pose)
        assert true[beam(sim, 0.0)] == pytest.approx(29.9 - 15.12, abs=1e-6)
        assert true[beam(sim, -math.pi / 2)] == pytest.approx(3.9 - 2.0, abs=1e-6)


def test_doors_are_open_unless_closed(sample_building):
    # West entrance D18 at (0, 15): the beam west from (2, 15) leaves the building through it.
    with make_sim(sample_building, x=2.0, y=15.0) as sim:
        assert sim.lidar.true_ranges(sim.true_pose)[beam(sim, math.pi)] == np.inf
    with make_sim(sample_building, x=2.0, y=15.0, closed_doors="D18") as sim:
        assert sim.world.closed_doors == ["D18"]
        assert sim.lidar.true_ranges(sim.true_pose)[beam(sim, math.pi)] == pytest.approx(2.12 - 0.1, abs=0.02)
    # Closed, the door also stops the robot driving out west through it.
    with make_sim(sample_building, x=2.0, y=15.0, yaw=math.pi, closed_doors="all", cmd_vel_timeout=0.0) as sim:
        # every door of the storey the world is of (the sample building has two)
        assert sim.world.closed_doors == [d.name for d in sample_building.doors if d.storey == sim.storey]
        sim.drive(1.0, 0.0, 3.0)
        assert sim.true_pose[0] - sim.config.robot.length / 2 > 0.09


def test_furniture_and_extra_obstacles_are_seen(sample_building):
    pallet = config.Obstacle("pallet", x=43.0, y=6.3, size_x=1.2, size_y=0.6, height=1.0)
    with make_sim(sample_building, [pallet], x=40.0, y=6.3) as sim:
        assert sim.lidar.true_ranges(sim.true_pose)[beam(sim, 0.0)] == pytest.approx(42.4 - 40.12, abs=1e-6)
    # TABLE01 is a 1.6 x 0.8 box centred at (20, 15), 0.75 m high: above the 0.3 m scan plane.
    with make_sim(sample_building, x=17.0, y=15.0) as sim:
        assert sim.lidar.true_ranges(sim.true_pose)[beam(sim, 0.0)] == pytest.approx(19.2 - 17.12, abs=1e-6)


def test_an_obstacle_below_the_scan_plane_is_not_seen(sample_building):
    low = config.Obstacle("cable_tray", x=43.0, y=6.3, size_x=1.2, size_y=0.6, height=0.2)
    with make_sim(sample_building, [low], x=40.0, y=6.3) as sim:
        assert sim.lidar.true_ranges(sim.true_pose)[beam(sim, 0.0)] > 10.0


def test_scan_geometry_and_range_noise(sample_building):
    with make_sim(sample_building, x=2.0, y=15.0, lidar_range_sigma=0.05) as sim:
        assert len(sim.lidar.angles) == 720
        assert sim.config.lidar.last_angle == pytest.approx(math.pi - math.radians(0.5))
        true = sim.lidar.true_ranges(sim.true_pose)
        scans = np.array([sim.lidar.scan(sim.true_pose) for _ in range(20)])
        hit = np.isfinite(true) & (true < 29.0)
        errors = scans[:, hit] - true[hit]
        assert np.std(errors) == pytest.approx(0.05, rel=0.1)
        assert abs(np.mean(errors)) < 0.005
        assert (~np.isfinite(true)).any() and np.all(scans[:, ~np.isfinite(true)] == np.inf)


def test_a_partial_scan_includes_both_end_beams():
    lidar = config.LidarConfig(angle_min=-math.pi / 2, angle_max=math.pi / 2, angle_increment=math.radians(1.0))
    assert lidar.beam_count == 181
    assert lidar.last_angle == pytest.approx(math.pi / 2)


def test_a_hit_closer_than_range_min_is_minus_inf(sample_building):
    # Laser 0.05 m from the east face... of wall x = 4 (west face 3.9): laser x = 3.85.
    with make_sim(sample_building, x=3.73, y=15.0, robot_length=0.2, range_min=0.1) as sim:
        assert sim.lidar.scan(sim.true_pose)[beam(sim, 0.0)] == -np.inf


def test_one_body_per_material_not_per_element(sample_building):
    with make_sim(sample_building) as sim:
        assert set(sim.world.bodies) == {"concrete", "drywall", "glass", "furniture"}
        assert all(len(ids) == 1 for ids in sim.world.bodies.values())


def test_big_meshes_are_split_below_pybullets_vertex_limit():
    vertices = np.random.default_rng(0).random((300, 3))
    faces = np.arange(300).reshape(100, 3)
    parts = list(world.chunks(vertices, faces, max_faces=40))
    assert [len(f) for _, f in parts] == [40, 40, 20]
    rebuilt = np.concatenate([v[f] for v, f in parts])
    assert np.array_equal(rebuilt, vertices[faces])


def test_unknown_closed_door_is_a_clear_error(sample_building):
    with pytest.raises(ValueError, match=r"unknown door 'D99' \(known: D01, D02"):
        make_sim(sample_building, closed_doors=["D01", "D99"])


def test_a_stair_on_the_scan_plane_is_seen_as_the_map_has_it(shared_ifc):
    """Duplex Level 1, flat A: the foot of the stair (its stringer at x = 7.37, y < -11.1) crosses the lidar's plane and the
    BIM grid has it occupied, so the simulated lidar must return it (it saw through it, and AMCL
    jumped to the mirror-image flat); "other" elements off the plane (the floor slab) stay out."""
    from birs_planner.grid import rasterize as bim_grid
    duplex = shared_ifc("duplex.ifc")
    with make_sim(duplex, x=6.8, y=-11.5, yaw=0.0, storey="Level 1") as sim:
        ahead = sim.lidar.scan(sim.true_pose)[beam(sim, 0.0)]
        assert ahead == pytest.approx(7.37 - (6.8 + sim.config.lidar.offset_x), abs=0.05), "the stair is seen through"
    grid = bim_grid.rasterize(duplex, storey="Level 1")
    col, row = grid.world_to_cell(7.39, -11.5)
    assert grid.occupancy[int(row), int(col)] == 100  # the map AMCL localizes on agrees
    pieces, _ = world.collect_triangles(duplex, storey="Level 1", scan_height=0.3)
    kept = pieces["other"]
    assert all(v[:, 2].min() < 0.3 < v[:, 2].max() for v, _ in kept)
    on_storey = [e for e in duplex.elements_on("Level 1") if e.category == "other" and e.mesh is not None]
    assert 0 < len(kept) < len(on_storey), "some 'other' elements (slabs) lie off the scan plane"


def test_triangles_read_in_a_child_build_the_same_world(sample_building, tmp_path):
    """The simulator node's path (world.read_triangles): the same bodies and scans as from the model."""
    from birs_planner import bim
    from conftest import SAMPLE_IFC
    cfg, _ = config.from_params({"x": 30.0, "y": 28.0, "closed_doors": "all"})
    triangles = world.read_triangles(SAMPLE_IFC, cfg.closed_doors, cfg.storey, cfg.lidar.height, str(tmp_path))
    direct = world.BuildingTriangles.of(sample_building, cfg.closed_doors, storey=cfg.storey,
                                        scan_height=cfg.lidar.height)
    assert triangles.storey == direct.storey and triangles.closed_doors == direct.closed_doors
    assert sorted(triangles.pieces) == sorted(direct.pieces)
    with Simulation(triangles, cfg) as from_child, Simulation(sample_building, cfg) as from_model:
        np.testing.assert_array_equal(from_child.lidar.true_ranges(from_child.true_pose),
                                      from_model.lidar.true_ranges(from_model.true_pose))
        assert from_child.world.closed_doors == from_model.world.closed_doors
    with pytest.raises(bim.BuildingError, match=r"sample_floor\.ifc: closed_doors: unknown door 'nope'"):
        world.read_triangles(SAMPLE_IFC, ("nope",), cache_dir=str(tmp_path))
