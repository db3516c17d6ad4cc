"""jackal_sim2d with several robots in one world: they see and stop each other (issue 21)."""
import math

import numpy as np
import pytest

from jackal_sim2d import config
from jackal_sim2d.simulation import Simulation

#: Corridor W runs north-south over x 0-4 m: two robots face each other in it.
FACING = [("jackal1", (2.0, 10.0, math.pi / 2)), ("jackal2", (2.0, 14.0, -math.pi / 2))]


def make_sim(building, robots, **params):
    cfg, unused = config.from_params({"cmd_vel_timeout": 0.0, **params})
    assert not unused
    return Simulation(building, cfg, (), (), robots=robots)


def test_two_robots_driving_at_each_other_stop_touching_never_overlapping(sample_building):
    length = config.SimConfig().robot.length
    with make_sim(sample_building, FACING) as sim:
        contacts = set()
        for _ in range(400):  # 4 s at 1 m/s each: 8 m of commanded motion, 4 m apart
            for name in sim.names:
                sim.set_command(1.0, 0.0, robot=name)
            for name, result in sim.step_all().items():
                contacts.update((name, other) for other in result.bumped_into)
            north_edge = sim.member("jackal1").robot.y + length / 2
            south_edge = sim.member("jackal2").robot.y - length / 2
            assert north_edge <= south_edge + 1e-3, "the robots overlap"
        assert contacts and contacts <= {("jackal1", "jackal2"), ("jackal2", "jackal1")}, contacts
        assert south_edge - north_edge < 0.05, "they stand nose to nose, stopped by each other"
        assert not sim.in_collision("jackal1") and not sim.in_collision("jackal2")
        # one backs away: it is free to go
        stopped_at = sim.member("jackal1").robot.y
        for _ in range(100):
            sim.set_command(-1.0, 0.0, robot="jackal1")
            sim.step_all()
        assert sim.member("jackal1").robot.y < stopped_at - 0.5


def test_each_lidar_sees_the_other_robot_but_not_its_own_box(sample_building):
    cfg = config.SimConfig()
    alone = Simulation(sample_building, cfg, robots=[FACING[0]])
    fleet = Simulation(sample_building, cfg, robots=FACING)
    try:
        pose = FACING[0][1]
        angles = fleet.member("jackal1").lidar.angles
        ahead, behind = int(np.argmin(np.abs(angles))), int(np.argmin(np.abs(np.abs(angles) - math.pi)))
        with_other = fleet.member("jackal1").lidar.true_ranges(pose)
        without = alone.lidar.true_ranges(pose)
        # ahead: jackal2's near face, 4 m minus the half lengths (and the laser's offset)
        expected = 4.0 - cfg.robot.length / 2 - cfg.lidar.offset_x
        assert with_other[ahead] == pytest.approx(expected, abs=0.02)
        assert without[ahead] > 10.0
        assert with_other[behind] == pytest.approx(without[behind]) and with_other[behind] > 1.0
        # and jackal2 sees jackal1
        other = fleet.member("jackal2").lidar.true_ranges(FACING[1][1])
        assert other[ahead] == pytest.approx(expected, abs=0.02)
    finally:
        alone.close()
        fleet.close()


def test_a_fleet_refuses_overlapping_spawns_and_unknown_names(sample_building):
    with pytest.raises(ValueError, match="touching robot"):
        make_sim(sample_building, [("a", (2.0, 10.0, 0.0)), ("b", (2.2, 10.0, 0.0))])
    with pytest.raises(ValueError, match="unique"):
        make_sim(sample_building, [("a", (2.0, 10.0, 0.0)), ("a", (2.0, 14.0, 0.0))])
    with make_sim(sample_building, FACING) as sim:
        with pytest.raises(KeyError, match="jackal1, jackal2"):
            sim.set_command(1.0, 0.0, robot="jackal3")
        with pytest.raises(ValueError, match="another robot"):
            sim.teleport((2.0, 14.1, 0.0), robot="jackal1")


def test_the_first_robot_of_a_fleet_runs_as_it_would_alone(sample_building):
    """Same seed: the first robot's random streams are a one-robot simulation's."""
    far = ("jackal2", (50.0, 2.0, 0.0))  # ENTREPOT 4, out of the first robot's way
    with make_sim(sample_building, None, x=2.0, y=10.0) as alone, \
            make_sim(sample_building, [("jackal1", (2.0, 10.0, 0.0)), far]) as fleet:
        for _ in range(150):
            alone.set_command(0.4, 0.3)
            fleet.set_command(0.4, 0.3)
            a, f = alone.step(), fleet.step()
            assert (a.odometry is None) == (f.odometry is None)
            if a.odometry is not None:
                assert f.odometry.pose == pytest.approx(a.odometry.pose)
                assert f.odometry.true_pose == pytest.approx(a.odometry.true_pose)
        assert fleet.member("jackal2").robot.pose == far[1], "the second robot got no command"


def test_robot_groups_are_distinct_bits_apart_from_the_building():
    from jackal_sim2d import world
    groups = [world.robot_group(i) for i in range(world.MAX_ROBOTS)]
    assert len(set(groups)) == world.MAX_ROBOTS and max(groups) < 2 ** 31
    assert all(g & (world.GROUP_OPAQUE | world.GROUP_GLASS) == 0 for g in groups)
    mask = world.lidar_mask(1, 3)
    assert mask & groups[0] and mask & groups[2] and not mask & groups[1] and mask & world.GROUP_OPAQUE
    with pytest.raises(ValueError, match="1 to"):
        world.robot_group(world.MAX_ROBOTS)


def test_a_bad_fleet_file_is_a_config_error_naming_the_file(tmp_path):
    """The simulator reads the fleet file with birs_planner.planning.fleet.load_fleet (its cases: test_fleet)."""
    path = tmp_path / "fleet.yaml"
    path.write_text("- {name: jackal1, x: 2}\n")
    with pytest.raises(config.ConfigError, match="missing y") as err:
        config.load_robots(str(path))
    assert str(path) in str(err.value)


def test_the_sample_fleet_file_spawns_two_robots_facing_each_other(sample_building):
    import pathlib
    sample = pathlib.Path(__file__).resolve().parents[2] / "src/jackal_sim2d/config/robots_sample.yaml"
    robots = config.load_robots(str(sample))
    assert [name for name, _ in robots] == ["jackal1", "jackal2"]
    assert robots[1][1][2] == pytest.approx(-math.pi / 2, abs=1e-3)
    with make_sim(sample_building, robots) as sim:
        assert not any(sim.in_collision(name) for name in sim.names)
