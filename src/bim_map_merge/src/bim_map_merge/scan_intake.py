"""Which laser scans the merger merges, and the count of those it merged and skipped per robot.

No ROS here: the node hands in the scan's fields and a ``log`` with warn (rospy's).
"""
import math

import numpy as np

from bim_map_merge.pose_gate import why_not_merge


def laser_pose(translation, rotation):
    """(x, y, yaw, mirrored) of a laser from its map-frame translation and rotation quaternion
    (mirrored: upside down)."""
    t, q = translation, rotation
    r00 = 1.0 - 2.0 * (q.y * q.y + q.z * q.z)
    r10 = 2.0 * (q.x * q.y + q.w * q.z)
    r22 = 1.0 - 2.0 * (q.x * q.x + q.y * q.y)
    return t.x, t.y, math.atan2(r10, r00), r22 < 0.0


def beam_angles(angle_min, angle_increment, n, mirrored=False):
    """The map-frame-relative angles of a scan's ``n`` beams (negated for an upside-down laser)."""
    angles = angle_min + angle_increment * np.arange(n)
    return -angles if mirrored else angles


def why_not_scan(ranges, angle_min, angle_increment, status=None, gate_params=None):
    """Why a scan is not merged, as (format, *args), or None: it may be. ``ranges``: a float
    array; ``status``: the robot's latest LocalizationStatus (its position_std, yaw_std, lag),
    None when no localizer reports (merge all)."""
    if len(ranges) == 0:
        return ("empty scan",)
    if np.isnan(ranges).all():
        return ("every range is NaN",)
    if not (math.isfinite(angle_min) and math.isfinite(angle_increment) and angle_increment != 0):
        return ("bad angles (angle_min %s, angle_increment %s)", angle_min, angle_increment)
    if status is not None:
        why = why_not_merge(gate_params, status.position_std, status.yaw_std, status.lag)
        if why:
            return ("not merged while %s", why)
    return None


class ScanCounts:
    """Scans merged and skipped per robot ("" = the lone one); a skip warns at most every
    ``warn_period`` s per kind of reason. ``time()``: the current time in s."""

    def __init__(self, log, time, warn_period=5.0):
        self.log = log
        self.time = time
        self.warn_period = warn_period
        self.counts = {}  # robot -> [merged, skipped] scans so far
        self._last_warning = {}

    def _count(self, robot, merged):
        counts = self.counts.setdefault(robot, [0, 0])
        counts[0 if merged else 1] += 1
        return counts

    def merged(self, robot=""):
        self._count(robot, merged=True)

    def skip(self, why, *args, robot=""):
        """Count a skipped scan; warn at most every 5 s per kind of reason (``why`` is the format)."""
        skipped = self._count(robot, merged=False)[1]
        now = self.time()
        if now - self._last_warning.get(why, -1e9) >= self.warn_period or now < self._last_warning.get(why, 0.0):
            self._last_warning[why] = now
            self.log.warn("merger: scan skipped (%d so far): " + why, skipped, *args)

    def of(self, robot=""):
        """(merged, skipped) scans of ``robot`` so far."""
        merged, skipped = self.counts.get(robot, (0, 0))
        return merged, skipped
