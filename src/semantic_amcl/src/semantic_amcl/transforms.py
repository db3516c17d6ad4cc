"""2-D pose algebra the node needs (pure Python / numpy, no tf)."""
import math

import numpy as np


def compose(a, b):
    """Pose a (x, y, yaw) followed by pose b expressed in a's frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], math.remainder(a[2] + b[2], 2 * math.pi))


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], math.remainder(-a[2], 2 * math.pi))


def map_to_odom(map_base, odom_base):
    """The map -> odom transform making ``odom_base`` (odometry) land on ``map_base`` (the estimate)."""
    return compose(map_base, inverse(odom_base))


def quaternion_matrix(x, y, z, w):
    """3 x 3 rotation matrix of a unit quaternion."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (n > 0 and math.isfinite(n)):
        raise ValueError("invalid quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def beam_angles_in_base(quaternion, angles):
    """Directions (rad, base frame) of beams at ``angles`` in a laser frame rotated by ``quaternion``
    (x, y, z, w) relative to the base: handles lasers mounted upside down (amcl does the same by
    rotating each beam's direction)."""
    a = np.asarray(angles, dtype=np.float64)
    R = quaternion_matrix(*quaternion)
    dx = R[0, 0] * np.cos(a) + R[0, 1] * np.sin(a)
    dy = R[1, 0] * np.cos(a) + R[1, 1] * np.sin(a)
    return np.arctan2(dy, dx)
