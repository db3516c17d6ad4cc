"""Odometry motion model (Probabilistic Robotics table 5.6, ROS amcl diff-corrected)."""
import math

import numpy as np
import pytest

from semantic_amcl.sensors import DiffDriveParams, odometry_delta, sample_odometry

ZERO = DiffDriveParams(0.0, 0.0, 0.0, 0.0)


def compose(p, d):
    """Pose p (x, y, yaw) followed by the robot-frame motion d (dx, dy, dyaw)."""
    c, s = math.cos(p[2]), math.sin(p[2])
    return np.array([p[0] + c * d[0] - s * d[1], p[1] + s * d[0] + c * d[1], p[2] + d[2]])


def wrap(a):
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize("motion", [(1.0, 0.0, 0.0), (0.5, 0.2, 0.7), (-0.4, 0.0, 0.1), (0.0, 0.0, 1.2),
                                    (0.003, -0.002, 0.05), (0.0, 0.0, 0.0), (2.0, -1.0, -3.0)])
def test_zero_noise_reproduces_the_odometry_exactly(motion):
    rng = np.random.default_rng(0)
    prev = np.array([3.0, -2.0, 2.5])
    cur = compose(prev, motion)
    particles = np.array([[0.0, 0.0, 0.0], [10.0, 5.0, -1.0], [-4.0, 2.0, 3.1]])
    out = sample_odometry(particles, prev, cur, ZERO, rng)
    for p, q in zip(particles, out):
        expected = compose(p, motion)
        assert q[:2] == pytest.approx(expected[:2], abs=1e-12)
        assert float(wrap(q[2] - expected[2])) == pytest.approx(0.0, abs=1e-12)


def test_delta_decomposition():
    rot1, trans, rot2 = odometry_delta((0, 0, 0), (1, 1, math.pi / 2))
    assert rot1 == pytest.approx(math.pi / 4) and trans == pytest.approx(math.sqrt(2)) and rot2 == pytest.approx(math.pi / 4)
    assert odometry_delta((1, 1, 0.3), (1, 1, 0.5)) == (0.0, 0.0, pytest.approx(0.2))


def spread(params, motion, n=20000, seed=1):
    rng = np.random.default_rng(seed)
    prev = np.zeros(3)
    cur = compose(prev, motion)
    out = sample_odometry(np.zeros((n, 3)), prev, cur, params, rng)
    exact = compose(np.zeros(3), motion)
    return out, exact


def test_noise_is_centred_and_grows_with_each_alpha():
    straight, turn = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    base = DiffDriveParams(0.05, 0.05, 0.05, 0.05)
    out, exact = spread(base, straight)
    # unbiased: the distance travelled, and sideways; (x shrinks by E[cos(heading noise)], as it should)
    assert np.hypot(out[:, 0], out[:, 1]).mean() == pytest.approx(1.0, abs=0.01)
    assert out[:, 1].mean() == pytest.approx(0.0, abs=0.01)
    assert float(wrap(out[:, 2]).mean()) == pytest.approx(0.0, abs=0.01)

    def stds(params, motion):
        o, e = spread(params, motion)
        return np.hypot(o[:, 0] - e[0], o[:, 1] - e[1]).std(), np.abs(wrap(o[:, 2] - e[2])).mean()

    pos0, yaw0 = stds(base, straight)
    # alpha2: rotation noise from translation; alpha3: translation noise from translation
    assert stds(DiffDriveParams(0.05, 0.5, 0.05, 0.05), straight)[1] > 2 * yaw0
    assert stds(DiffDriveParams(0.05, 0.05, 0.5, 0.05), straight)[0] > 2 * pos0
    # alpha1 has (almost) no effect on a straight move, and a turn on the spot has no translation
    assert stds(DiffDriveParams(0.5, 0.05, 0.05, 0.05), straight)[1] == pytest.approx(yaw0, rel=0.15)
    turn_yaw = stds(base, turn)[1]
    assert stds(DiffDriveParams(0.5, 0.05, 0.05, 0.05), turn)[1] > 2 * turn_yaw  # alpha1: rotation from rotation
    # alpha4: translation noise from rotation, even turning on the spot; none without it
    o, _ = spread(DiffDriveParams(0.05, 0.05, 0.05, 0.0), turn)
    assert np.abs(o[:, :2]).max() < 1e-12
    o1, _ = spread(base, turn)
    o2, _ = spread(DiffDriveParams(0.05, 0.05, 0.05, 0.5), turn)
    assert np.hypot(o2[:, 0], o2[:, 1]).std() > 2 * np.hypot(o1[:, 0], o1[:, 1]).std() > 0
    # the sampled spread matches table 5.6: sd(trans) = sqrt(alpha3) * trans for a straight move
    o, e = spread(DiffDriveParams(0.0, 0.0, 0.04, 0.0), straight)
    assert (o[:, 0] - e[0]).std() == pytest.approx(0.2, rel=0.03)


def test_backwards_motion_is_not_two_half_turns():
    # reversing 1 m: rot1 = pi, but the noise must be that of a straight move
    params = DiffDriveParams(0.2, 0.01, 0.01, 0.2)
    back, exact = spread(params, (-1.0, 0.0, 0.0))
    fwd, exact_f = spread(params, (1.0, 0.0, 0.0))
    assert back[:, 0].mean() == pytest.approx(exact[0], abs=0.02)
    assert np.abs(wrap(back[:, 2])).mean() == pytest.approx(np.abs(wrap(fwd[:, 2])).mean(), rel=0.1)


def test_invalid_alphas_rejected():
    with pytest.raises(ValueError, match="odom_alpha3"):
        DiffDriveParams(0.2, 0.2, -1.0, 0.2)
    with pytest.raises(ValueError, match="odom_alpha1"):
        DiffDriveParams(float("nan"), 0.2, 0.2, 0.2)
