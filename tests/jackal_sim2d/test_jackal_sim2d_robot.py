"""jackal_sim2d robot: diff-drive kinematics within limits, collisions stop it before walls."""
import math

import pytest

from jackal_sim2d import config
from jackal_sim2d.robot import integrate_unicycle, limit_velocity
from jackal_sim2d.simulation import Simulation

WALL_X4_WEST_FACE = 3.9  # the wall between corridor W and the rooms east of it


def make_sim(building, obstacles=(), **params):
    cfg, unused = config.from_params(dict(params))
    assert not unused
    return Simulation(building, cfg, (), obstacles)


def footprint(pose, length=0.51, width=0.43):
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return [(x + c * u - s * v, y + s * u + c * v) for u in (-length / 2, length / 2) for v in (-width / 2, width / 2)]


@pytest.mark.parametrize("yaw", [0.0, math.radians(30.0)])
def test_driving_into_a_wall_stops_before_it_never_inside(sample_building, yaw):
    with make_sim(sample_building, x=2.0, y=15.0, yaw=yaw, cmd_vel_timeout=0.0) as sim:
        bumped = False
        for _ in range(500):  # 5 s at 1 m/s: 5 m of commanded motion, the wall is < 2 m away
            sim.set_command(1.0, 0.0)
            bumped |= sim.step().bumped
            assert max(px for px, _ in footprint(sim.true_pose)) < WALL_X4_WEST_FACE
            assert not sim.in_collision()
        assert bumped
        assert max(px for px, _ in footprint(sim.true_pose)) > WALL_X4_WEST_FACE - 0.02
        assert sim.robot.linear_velocity < 0.5  # it stands (creeps) at the wall, not driving on


def test_after_a_bump_the_robot_can_back_away(sample_building):
    with make_sim(sample_building, x=2.0, y=15.0, cmd_vel_timeout=0.0) as sim:
        sim.drive(1.0, 0.0, 3.0)
        at_wall = sim.true_pose[0]
        sim.drive(-1.0, 0.0, 1.0)
        assert sim.true_pose[0] < at_wall - 0.8


def test_a_robot_spawned_in_an_obstacle_may_only_move_out(sample_building):
    crate = config.Obstacle("crate", x=2.5, y=15.0, size_x=0.6, size_y=0.6)  # overlaps the robot's front
    with make_sim(sample_building, [crate], x=2.0, y=15.0, cmd_vel_timeout=0.0) as sim:
        assert sim.in_collision()
        sim.drive(0.5, 0.0, 0.5)
        assert sim.true_pose[0] == pytest.approx(2.0)
        sim.drive(-0.5, 0.0, 1.0)
        assert sim.true_pose[0] < 1.6 and not sim.in_collision()


def test_velocity_and_acceleration_limits():
    assert limit_velocity(0.0, 5.0, 2.0, 20.0, 0.01) == pytest.approx(0.2)
    assert limit_velocity(1.95, 5.0, 2.0, 20.0, 0.01) == pytest.approx(2.0)
    assert limit_velocity(1.0, -1.0, 2.0, 1.0, 0.5) == pytest.approx(0.5)
    assert limit_velocity(0.3, 0.35, 2.0, 20.0, 0.01) == pytest.approx(0.35)


def test_commands_are_clamped_to_the_jackal_limits(sample_building):
    with make_sim(sample_building, x=24.0, y=12.0, cmd_vel_timeout=0.0, max_linear_acceleration=4.0) as sim:
        sim.drive(5.0, 0.0, 0.25)
        assert sim.robot.linear_velocity == pytest.approx(1.0)  # 0.25 s at 4 m/s^2
        sim.drive(5.0, 0.0, 1.0)
        assert sim.robot.linear_velocity == pytest.approx(2.0)
        sim.drive(0.0, 10.0, 1.0)
        assert sim.robot.angular_velocity == pytest.approx(4.0)


def test_unicycle_arc_is_exact():
    x, y, yaw = 0.0, 0.0, 0.0
    for _ in range(100):  # a full circle of radius 1 in 100 steps
        x, y, yaw = integrate_unicycle(x, y, yaw, 1.0, 1.0, 2 * math.pi / 100)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert integrate_unicycle(0.0, 0.0, math.pi / 2, 1.0, 1.0, math.pi / 2) == pytest.approx((-1.0, 1.0, math.pi))


def test_the_robot_drives_a_circle_in_open_space(sample_building):
    # Open space M103 around (24, 13); tables are at (20, 15) and (28, 20).
    exact = dict(odom_noise_trans_from_trans=0.0, odom_noise_rot_from_rot=0.0, odom_noise_rot_from_trans=0.0)
    with make_sim(sample_building, x=24.0, y=12.0, cmd_vel_timeout=0.0, max_linear_acceleration=1000.0,
                  max_angular_acceleration=1000.0, **exact) as sim:
        sim.drive(1.0, 1.0, 2 * math.pi)
        assert sim.true_pose[:2] == pytest.approx((24.0, 12.0), abs=0.02)
        assert max(abs(a - b) for a, b in zip(sim.odom_pose, (0.0, 0.0, 0.0))) < 0.02


def test_without_fresh_commands_the_robot_stops(sample_building):
    with make_sim(sample_building, x=24.0, y=12.0, cmd_vel_timeout=0.5) as sim:
        sim.set_command(1.0, 0.0)
        for _ in range(200):
            sim.step()
        assert sim.robot.linear_velocity == 0.0
        assert sim.true_pose[0] == pytest.approx(24.5, abs=0.1)  # 0.5 s at 1 m/s, then braking


def test_teleport_moves_the_robot_but_not_its_odometry(sample_building):
    with make_sim(sample_building, x=2.0, y=15.0) as sim:
        odom_before = sim.odom_pose
        sim.teleport((60.0, 15.0, 1.0))
        assert sim.true_pose == pytest.approx((60.0, 15.0, 1.0))
        sim.step()
        assert sim.odom_pose == pytest.approx(odom_before)  # a kidnapping: odometry saw nothing
        assert not sim.in_collision()
        with pytest.raises(ValueError, match="inside or touching"):
            sim.teleport((WALL_X4_WEST_FACE + 0.05, 15.0, 0.0))  # in the wall
        with pytest.raises(ValueError, match="finite"):
            sim.teleport((math.nan, 15.0, 0.0))
        assert sim.true_pose == pytest.approx((60.0, 15.0, 1.0))  # refused: it stays
        sim.set_command(1.0, 0.0)
        for _ in range(100):
            sim.step()
        assert sim.true_pose[0] > 60.2  # and drives on from there (scans see the new place)


def _two_storey_building():
    """A wall across x = 3 on the ground floor (L0, 0 m) only; L1 (3 m) is open: walls at its edges."""
    import numpy as np
    from birs_planner import bim

    def slab(x0, y0, x1, y1, z0, z1):
        v = np.array([(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
                      (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)], dtype=float)
        f = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5],
                      [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
        return bim.Mesh(v, f)

    def wall(name, storey, x0, x1, z0):
        return bim.Element(id=name, name=name, ifc_class="IfcWall", category="wall", material_class="concrete",
                           storey=storey, mesh=slab(x0, -5.0, x1, 5.0, z0, z0 + 2.8))
    rooms = [bim.Room(id=s, name=s, storey=s, footprint=[(-10, -5), (10, -5), (10, 5), (-10, 5)]) for s in ("L0", "L1")]
    return bim.Building(name="two storeys", storeys=[bim.Storey("L0", "L0", 0.0), bim.Storey("L1", "L1", 3.0)],
                        rooms=rooms, elements=[wall("ground", "L0", 2.9, 3.1, 0.0), wall("upper", "L1", 9.0, 9.2, 3.0)])


@pytest.mark.parametrize("storey, wall_x", [("L0", 2.9), ("L1", 9.0)])
def test_the_simulator_drives_on_one_storey_whose_floor_is_z0(storey, wall_x):
    sim = Simulation(_two_storey_building(), config.SimConfig(spawn_x=0.0, spawn_y=0.0, storey=storey))
    try:
        # the lidar sees the wall of its own storey straight ahead, never the other storey's
        ranges = sim.lidar.true_ranges(sim.true_pose)
        ahead = ranges[int(abs(sim.lidar.angles).argmin())]
        assert ahead == pytest.approx(wall_x - sim.lidar.origin(sim.true_pose)[0], abs=0.05)
    finally:
        sim.close()


def test_an_unknown_storey_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="unknown storey 'L7'.*L0, L1"):
        Simulation(_two_storey_building(), config.SimConfig(storey="L7"))
