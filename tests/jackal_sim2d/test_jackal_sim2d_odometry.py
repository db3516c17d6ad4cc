"""jackal_sim2d odometry: drift grows with the distance travelled at the configured rate."""
import math

import numpy as np
import pytest

from jackal_sim2d import config
from jackal_sim2d.odometry import Odometry, compose, inverse
from jackal_sim2d.simulation import Simulation

EXACT = config.OdometryNoise(trans_from_trans=0.0, trans_from_rot=0.0, rot_from_rot=0.0, rot_from_trans=0.0)
RUNS = 200


def drive_straight(noise, seed, distances, step=0.1):
    """Odometry poses after each of ``distances`` (m, increasing) of straight driving."""
    odom = Odometry(noise, np.random.default_rng(seed))
    travelled, poses = 0.0, []
    for target in distances:
        while travelled < target - 1e-9:
            odom.update(step, 0.0, 0.01)
            travelled += step
        poses.append(odom.pose)
    return poses


def errors_after(noise, distances, step=0.1):
    """(runs, len(distances), 3) odometry errors (x along track, y across, yaw) over seeded runs."""
    return np.array([[(p[0] - d, p[1], p[2]) for p, d in zip(drive_straight(noise, seed, distances, step), distances)]
                     for seed in range(RUNS)])


def test_zero_noise_gives_exact_odometry(sample_building):
    cfg = config.SimConfig(odometry=EXACT, spawn_x=24.0, spawn_y=12.0, spawn_yaw=0.3,
                           robot=config.RobotConfig(cmd_vel_timeout=0.0))
    with Simulation(sample_building, cfg) as sim:
        for v, w in ((1.0, 0.0), (0.5, 1.0), (0.0, -2.0), (1.5, 0.2)):
            sim.drive(v, w, 1.0)
        expected = compose(inverse(sim.spawn), sim.true_pose)
        assert sim.odom_pose == pytest.approx(expected, abs=1e-9)
        assert sim.map_to_odom() == pytest.approx(sim.spawn, abs=1e-9)


def test_a_systematic_scale_error_drifts_linearly_with_distance():
    noise = config.OdometryNoise(trans_from_trans=0.0, rot_from_rot=0.0, rot_from_trans=0.0, trans_scale_error=0.01)
    (x10, _, _), (x20, _, _) = drive_straight(noise, 0, [10.0, 20.0])
    assert x10 - 10.0 == pytest.approx(0.1, rel=1e-6)
    assert x20 - 20.0 == pytest.approx(0.2, rel=1e-6)  # twice the error after 10 m


def test_translation_random_walk_has_the_configured_spread():
    noise = config.OdometryNoise(trans_from_trans=0.0004, rot_from_rot=0.0, rot_from_trans=0.0)
    errors = errors_after(noise, [10.0, 20.0])
    along = errors[:, :, 0]
    std10, std20 = along.std(axis=0)
    assert std10 == pytest.approx(math.sqrt(0.0004 * 10.0), rel=0.15)
    assert std20 == pytest.approx(math.sqrt(0.0004 * 20.0), rel=0.15)
    assert 1.2 < std20 / std10 < 1.65  # variance proportional to distance: ratio sqrt(2)
    assert abs(along[:, 1].mean()) < 4 * std20 / math.sqrt(RUNS)  # zero mean
    assert np.all(errors[:, :, 1:] == 0.0)  # translation noise alone never turns the robot


def test_heading_drift_from_translation_grows_with_distance():
    noise = config.OdometryNoise(trans_from_trans=0.0, rot_from_rot=0.0, rot_from_trans=0.0001)
    errors = errors_after(noise, [10.0, 20.0])
    yaw10, yaw20 = errors[:, :, 2].std(axis=0)
    assert yaw10 == pytest.approx(math.sqrt(0.0001 * 10.0), rel=0.15)
    assert yaw20 == pytest.approx(math.sqrt(0.0001 * 20.0), rel=0.15)
    # The heading error bends the path: the lateral error grows like D^1.5 (ratio 2.83).
    lat10, lat20 = errors[:, :, 1].std(axis=0)
    assert 2.3 < lat20 / lat10 < 3.4


def test_default_noise_position_error_grows_as_predicted():
    noise = config.OdometryNoise()
    errors = errors_after(noise, [10.0, 20.0])
    rms10, rms20 = np.sqrt((errors[:, :, :2] ** 2).sum(axis=2).mean(axis=0))

    def predicted(d):  # along-track random walk + lateral error of the heading random walk
        return math.sqrt(noise.trans_from_trans * d + noise.rot_from_trans * d ** 3 / 3.0)

    assert rms10 == pytest.approx(predicted(10.0), rel=0.15)
    assert rms20 == pytest.approx(predicted(20.0), rel=0.15)
    assert 2.0 < rms20 / rms10 < 3.2  # between linear and D^1.5 growth
    assert 0.05 < rms10 < 0.4  # decimetres after 10 m: a skid-steered Jackal without IMU


def test_drift_does_not_depend_on_the_physics_step():
    noise = config.OdometryNoise(trans_from_trans=0.0004, rot_from_rot=0.0, rot_from_trans=0.0)
    fine = errors_after(noise, [5.0], step=0.02)[:, 0, 0].std()
    coarse = errors_after(noise, [5.0], step=0.25)[:, 0, 0].std()
    assert fine == pytest.approx(coarse, rel=0.25)
    assert fine == pytest.approx(math.sqrt(0.0004 * 5.0), rel=0.15)


def test_rotation_noise_from_turning_in_place():
    noise = config.OdometryNoise(trans_from_trans=0.0, rot_from_rot=0.0025, rot_from_trans=0.0)
    final = []
    for seed in range(RUNS):
        odom = Odometry(noise, np.random.default_rng(seed))
        for _ in range(40):  # a full turn in steps of 9 deg
            odom.update(0.0, 2 * math.pi / 40, 0.01)
        final.append(odom.pose)
    final = np.array(final)
    assert np.angle(np.exp(1j * final[:, 2])).std() == pytest.approx(math.sqrt(0.0025 * 2 * math.pi), rel=0.15)
    assert np.all(final[:, :2] == 0.0)


def test_standing_still_does_not_drift():
    odom = Odometry(config.OdometryNoise(trans_scale_error=0.05), np.random.default_rng(1))
    for _ in range(1000):
        odom.update(0.0, 0.0, 0.01)
    assert odom.pose == (0.0, 0.0, 0.0)


def test_same_seed_same_drift():
    a = drive_straight(config.OdometryNoise(), 7, [3.0])
    b = drive_straight(config.OdometryNoise(), 7, [3.0])
    c = drive_straight(config.OdometryNoise(), 8, [3.0])
    assert a == b and a != c
