"""jackal_sim2d per storey (issue 37): the world is one storey's at a time and switches without a
restart; extra obstacles and UWB anchors belong to a storey (absent: the start storey)."""
import math

import numpy as np
import pytest

from birs_planner import bim
from jackal_sim2d import config, world
from jackal_sim2d.simulation import Simulation
from storey_building import FIRST_PARTITION_Y, GROUND_PARTITION_X, HALL, LIFT_SPOT, two_storeys

LASER_X = LIFT_SPOT[0] + config.LidarConfig().offset_x
GROUND_AHEAD = GROUND_PARTITION_X - 0.1 - LASER_X  # the partition's west face
FIRST_AHEAD = HALL - 0.1 - LASER_X  # the east wall's inner face


def make_sim(anchors=(), obstacles=(), **params):
    cfg, unused = config.from_params({"x": LIFT_SPOT[0], "y": LIFT_SPOT[1], "yaw": 0.0, "cmd_vel_timeout": 0.0,
                                      **params})
    assert not unused
    return Simulation(two_storeys(), cfg, anchors, obstacles)


def ahead(sim):
    """The true range of the beam straight ahead of the first robot."""
    ranges = sim.lidar.true_ranges(sim.true_pose)
    return ranges[int(np.argmin(np.abs(sim.lidar.angles)))]


def test_the_world_starts_on_the_configured_storey_and_switches_by_name_or_global_id():
    with make_sim(storey="Ground") as sim:
        assert sim.storey == "Ground"
        assert ahead(sim) == pytest.approx(GROUND_AHEAD, abs=1e-3)
        ground_bodies = sim.world.bodies
        assert sim.set_storey("First") is True
        assert sim.storey == "First" and sim.true_pose == (LIFT_SPOT[0], LIFT_SPOT[1], 0.0)
        assert ahead(sim) == pytest.approx(FIRST_AHEAD, abs=1e-3), "the scan is ray-cast in First's world"
        assert sim.set_storey("First") is False, "the world is of that storey already: nothing to do"
        assert sim.set_storey("g") is True and sim.storey == "Ground"  # a GlobalId
        assert ahead(sim) == pytest.approx(GROUND_AHEAD, abs=1e-3), "First's bodies are hidden from the rays"
        assert sim.world.bodies == ground_bodies, "a storey visited before is shown again, not rebuilt"
    with make_sim(storey="f") as sim:
        assert sim.storey == "First"


def test_without_a_storey_parameter_it_starts_on_the_buildings_default():
    with make_sim() as sim:
        assert sim.storey == two_storeys().storey_name() == "Ground"  # tied rooms: the lowest


def test_an_unknown_storey_is_a_clear_error_and_the_world_stays():
    with make_sim(storey="Ground") as sim:
        with pytest.raises(ValueError, match=r"unknown storey 'Attic' \(known: Ground, First\)"):
            sim.set_storey("Attic")
        with pytest.raises(ValueError, match=r"no storey named \(known: Ground, First\)"):
            sim.set_storey("")
        assert sim.storey == "Ground" and ahead(sim) == pytest.approx(GROUND_AHEAD, abs=1e-3)
    with pytest.raises(ValueError, match="unknown storey 'Attic'"):
        make_sim(storey="Attic")


def test_a_robot_the_new_storey_puts_in_a_wall_can_drive_out_of_it_only():
    start_y = FIRST_PARTITION_Y + 0.2  # its rear 0.155 m over First's partition (y 7.9 to 8.1)
    with make_sim(storey="Ground", x=3.0, y=start_y, yaw=math.pi / 2) as sim:
        assert not sim.in_collision()
        sim.set_storey("First")
        assert sim.in_collision()
        assert sim.drive(-0.5, 0.0, 0.5)[-1].bumped and sim.true_pose[1] == start_y, "deeper in: refused"
        sim.drive(0.5, 0.0, 1.0)
        assert sim.true_pose[1] > start_y + 0.4 and not sim.in_collision()


def test_extra_obstacles_exist_on_their_storey_only():
    crate = config.Obstacle("crate", 4.0, 5.0, 0.5, 2.0)  # no storey: the start storey, Ground
    pallet = config.Obstacle("pallet", 5.0, 5.0, 0.5, 2.0, storey="First")
    with make_sim(obstacles=[crate, pallet], storey="Ground") as sim:
        assert [o.name for o in sim.obstacles] == ["crate"]
        assert ahead(sim) == pytest.approx(4.0 - 0.25 - LASER_X, abs=1e-3)
        sim.set_storey("First")
        assert [o.name for o in sim.obstacles] == ["pallet"]
        assert ahead(sim) == pytest.approx(5.0 - 0.25 - LASER_X, abs=1e-3)
    with make_sim(obstacles=[crate, pallet], storey="First") as sim:  # now First is the start storey
        assert [o.name for o in sim.obstacles] == ["crate", "pallet"]


def test_uwb_ranges_come_from_the_anchors_of_the_robots_storey_only():
    below = config.Anchor("A1", "A1", 2.0, 8.0, 1.5)  # no storey: the start storey
    above = config.Anchor("A2", "A2", 2.0, 2.0, 1.5, storey="f")  # by GlobalId
    with make_sim(anchors=[below, above], storey="Ground", uwb_nlos_probability=0.0) as sim:
        assert [m.anchor_id for m in sim.uwb.measure(sim.true_pose)] == ["A1"]
        sim.set_storey("First")
        (measured,) = sim.uwb.measure(sim.true_pose)
        assert measured.anchor_id == "A2" and sim.anchors[0].storey == "First"
        # z is above the floor of the anchor's storey, as the tag's is
        assert measured.true_range == pytest.approx(math.hypot(3.0, 1.5 - config.UwbConfig().tag_height))


def test_an_anchor_or_obstacle_on_an_unknown_storey_is_refused_by_name():
    with pytest.raises(ValueError, match=r"anchor A9: unknown storey 'Attic' \(known: Ground, First\)"):
        make_sim(anchors=[config.Anchor("A9", "A9", 1.0, 1.0, 1.0, storey="Attic")])
    with pytest.raises(ValueError, match=r"obstacle box: unknown storey 'Cellar'"):
        make_sim(obstacles=[config.Obstacle("box", 1.0, 1.0, 1.0, 1.0, storey="Cellar")])


def test_yaml_entries_take_an_optional_storey(tmp_path):
    anchors = tmp_path / "anchors.yaml"
    anchors.write_text("- {id: A1, x: 1, y: 2, z: 1}\n- {id: A2, x: 1, y: 2, z: 1, storey: Niveau 1}\n")
    assert [a.storey for a in config.load_anchors(str(anchors))] == ["", "Niveau 1"]
    obstacles = tmp_path / "obstacles.yaml"
    obstacles.write_text("- {name: p, x: 1, y: 2, size_x: 1, size_y: 1, storey: 'Level 2'}\n")
    assert config.load_obstacles(str(obstacles))[0].storey == "Level 2"
    obstacles.write_text("- {name: p, x: 1, y: 2, size_x: 1, size_y: 1, storey: [a, b]}\n")
    with pytest.raises(config.ConfigError, match=r"obstacle 1 \(p\): storey must be a storey's name"):
        config.load_obstacles(str(obstacles))


def test_every_storey_read_in_a_child_as_the_node_does(tmp_path, sample_building):
    """world.read_storeys: one read of the model, the triangles of each storey (whatever storeys the
    sample building has), the start storey as Building.storey resolves it."""
    from conftest import SAMPLE_IFC
    storeys = world.read_storeys(SAMPLE_IFC, scan_height=0.3, cache_dir=str(tmp_path))
    assert list(storeys.storeys) == [s.name for s in sample_building.storeys]
    assert storeys.start == sample_building.storey_name()
    direct = world.BuildingTriangles.of(sample_building, storey=storeys.start, scan_height=0.3)
    assert sorted(storeys.storeys[storeys.start].pieces) == sorted(direct.pieces)
    with pytest.raises(bim.BuildingError, match=r"sample_floor\.ifc: unknown storey 'Attic'"):
        world.read_storeys(SAMPLE_IFC, storey="Attic", cache_dir=str(tmp_path))


def test_a_building_without_storeys_has_the_one_storey_named_empty():
    flat = bim.Building(name="flat", elements=[e for e in two_storeys().elements if e.storey == "Ground"])
    storeys = world.StoreyTriangles.of(flat)
    assert list(storeys.storeys) == [""] and storeys.start == "" and storeys.resolve("") == ""
    with pytest.raises(ValueError, match=r"unknown storey 'Ground' \(known: none\)"):
        storeys.resolve("Ground")
