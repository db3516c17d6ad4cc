"""Odometry motion model of a differential-drive robot (ROS amcl ``odom_model_type: diff-corrected``).

Probabilistic Robotics (Thrun, Burgard, Fox 2005), table 5.6 ``sample_motion_model_odometry``:
the odometry change between two readings is a rotation ``rot1`` towards the direction of
travel, a translation ``trans`` and a final rotation ``rot2``; each is perturbed by zero-mean
Gaussian noise whose *variance* is a mix of the squared motion components, then applied to
every particle. As in ROS amcl (``AMCLOdom::UpdateAction``):

* a translation under 1 cm draws its noise as if it were a pure rotation (amcl sets
  ``rot1 = 0`` there; we keep the exact direction for the motion itself, so zero noise
  reproduces the odometry exactly however small the step);
* the rotation noise uses the smaller of ``rot1`` and ``rot1 - pi`` so driving backwards is
  not mistaken for two half turns;
* ``odom_alpha1..4`` are amcl's names: alpha1 = rotation noise from rotation, alpha2 =
  rotation noise from translation, alpha3 = translation noise from translation, alpha4 =
  translation noise from rotation (amcl's ``diff-corrected``, which takes the square root of
  the variance; the old ``diff`` model used the variance as a standard deviation).

All functions work on (N, 3) arrays of all particles at once.
"""
from dataclasses import dataclass
import math

import numpy as np


def angle_diff(a, b):
    """a - b wrapped to [-pi, pi) (works on arrays)."""
    return (np.asarray(a) - np.asarray(b) + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class DiffDriveParams:
    """Noise of :func:`sample_odometry` (Probabilistic Robotics table 5.6; ROS amcl defaults)."""

    alpha1: float = 0.2  #: ``odom_alpha1``: rotation variance per squared rotation (rad^2/rad^2)
    alpha2: float = 0.2  #: ``odom_alpha2``: rotation variance per squared translation (rad^2/m^2)
    alpha3: float = 0.2  #: ``odom_alpha3``: translation variance per squared translation (m^2/m^2)
    alpha4: float = 0.2  #: ``odom_alpha4``: translation variance per squared rotation (m^2/rad^2)

    def __post_init__(self):
        for name in ("alpha1", "alpha2", "alpha3", "alpha4"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"odom_{name} must be a finite number >= 0, got {v}")


#: below this translation (m) the noise is that of a pure rotation (ROS amcl)
MIN_TRANSLATION_FOR_HEADING = 0.01


def odometry_delta(prev, cur):
    """(rot1, trans, rot2) taking odometry pose ``prev`` (x, y, yaw) to ``cur``."""
    dx, dy = cur[0] - prev[0], cur[1] - prev[1]
    trans = math.hypot(dx, dy)
    rot1 = 0.0 if trans == 0.0 else float(angle_diff(math.atan2(dy, dx), prev[2]))
    rot2 = float(angle_diff(angle_diff(cur[2], prev[2]), rot1))
    return rot1, trans, rot2


def _fold(a):
    """|a| or |a - pi|, whichever is smaller: the size of a turn, forwards or backwards."""
    return min(abs(float(angle_diff(a, 0.0))), abs(float(angle_diff(a, math.pi))))


def sample_odometry(particles, prev, cur, params, rng):
    """Move every particle (N, 3) by the odometry change ``prev`` -> ``cur`` with sampled noise; new array."""
    particles = np.asarray(particles, dtype=np.float64)
    rot1, trans, rot2 = odometry_delta(prev, cur)
    # noise magnitudes: a backwards move has rot1 ~ +-pi; count the smaller turn
    if trans < MIN_TRANSLATION_FOR_HEADING:
        rot1_n, rot2_n = 0.0, _fold(angle_diff(cur[2], prev[2]))
    else:
        rot1_n, rot2_n = _fold(rot1), _fold(rot2)
    a1, a2, a3, a4 = params.alpha1, params.alpha2, params.alpha3, params.alpha4
    n = particles.shape[0]
    sd_rot1 = math.sqrt(a1 * rot1_n ** 2 + a2 * trans ** 2)
    sd_trans = math.sqrt(a3 * trans ** 2 + a4 * rot1_n ** 2 + a4 * rot2_n ** 2)
    sd_rot2 = math.sqrt(a1 * rot2_n ** 2 + a2 * trans ** 2)
    r1 = rot1 - (rng.normal(0.0, sd_rot1, n) if sd_rot1 > 0 else 0.0)
    tr = trans - (rng.normal(0.0, sd_trans, n) if sd_trans > 0 else 0.0)
    r2 = rot2 - (rng.normal(0.0, sd_rot2, n) if sd_rot2 > 0 else 0.0)
    out = np.empty_like(particles)
    heading = particles[:, 2] + r1
    out[:, 0] = particles[:, 0] + tr * np.cos(heading)
    out[:, 1] = particles[:, 1] + tr * np.sin(heading)
    out[:, 2] = angle_diff(particles[:, 2] + r1 + r2, 0.0)
    return out
