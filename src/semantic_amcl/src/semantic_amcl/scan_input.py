"""A laser scan as the node receives it (LaserScan's fields) -> :class:`~semantic_amcl.sensors.Scan`
in the base frame, and the figures of an update the node reports on amcl_status (no ROS in here)."""
import math

import numpy as np

from .initial_pose import finite
from .sensors import Scan, ScanError
from .transforms import beam_angles_in_base


def scan_in_base(ranges, angle_min, angle_increment, range_min, range_max, laser_xy, laser_quaternion, params):
    """The Scan of a LaserScan whose laser stands at ``laser_xy`` in the base frame, rotated by
    ``laser_quaternion`` (x, y, z, w); range limits from ``params`` (AmclParams.scan_limits).
    Raises ScanError (or ValueError) for a scan with no beam, no usable angles or no usable beam."""
    if not (finite(angle_min, angle_increment)) or not ranges:
        raise ScanError(f"{len(ranges)} ranges, angle_min {angle_min}, increment {angle_increment}")
    angles = beam_angles_in_base(laser_quaternion, angle_min + angle_increment * np.arange(len(ranges)))
    lo, hi = params.scan_limits(range_min, range_max)
    return Scan.from_ranges(ranges, angles, lo, hi, laser_pose=(laser_xy[0], laser_xy[1], 0.0))


def estimate_spread(estimate):
    """(position_std, yaw_std) of a pose estimate: the standard deviation along the most
    uncertain horizontal direction (m), and of the heading (rad)."""
    position_std = float(math.sqrt(max(np.linalg.eigvalsh(estimate.cov[:2, :2])[-1], 0.0)))
    yaw_std = float(math.sqrt(max(estimate.cov[2, 2], 0.0)))
    return position_std, yaw_std
