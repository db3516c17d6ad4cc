"""A laser scan as the sensor models want it: ranges and beam angles in the robot's frame.

ROS ``sensor_msgs/LaserScan`` conventions (REP 117) are resolved once, here:

* ``+inf`` (no return) and readings at or above ``range_max`` are *max readings*
  (``range == range_max``): evidence of free space along the beam, which the beam model
  explains with its z_max term and the likelihood field skips (as ROS amcl does);
* ``NaN``, ``-inf`` (too close to measure) and readings below ``range_min`` carry no range
  and are dropped (ROS amcl turns readings <= range_min into max readings, and lets a NaN
  poison the beam model's weights).
"""
from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np


class ScanError(ValueError):
    """A scan that cannot be used (no beams, bad limits); the message says why."""


@dataclass(frozen=True)
class Scan:
    ranges: np.ndarray  #: (K,) metres, valid beams only, max readings == range_max
    angles: np.ndarray  #: (K,) beam directions in the base frame, rad
    range_max: float  #: metres
    origin: Tuple[float, float] = (0.0, 0.0)  #: laser position in the base frame, metres

    @property
    def is_max(self):
        return self.ranges >= self.range_max

    def __len__(self):
        return int(self.ranges.size)

    @classmethod
    def from_ranges(cls, ranges, angles, range_min, range_max, laser_pose=(0.0, 0.0, 0.0)):
        """Scan from raw ranges and beam angles in the *laser* frame (``laser_pose`` = x, y, yaw in base).

        Raises :class:`ScanError` for an empty scan, one without a usable beam, or impossible limits."""
        r = np.asarray(ranges, dtype=np.float64).ravel()
        a = np.asarray(angles, dtype=np.float64).ravel()
        if r.size == 0:
            raise ScanError("empty scan (no ranges)")
        if r.size != a.size:
            raise ScanError(f"{r.size} ranges but {a.size} beam angles")
        range_min, range_max = float(range_min), float(range_max)
        if not (math.isfinite(range_max) and range_max > 0):
            raise ScanError(f"range_max must be a positive number, got {range_max}")
        if not math.isfinite(range_min) or range_min < 0:
            range_min = 0.0
        with np.errstate(invalid="ignore"):
            valid = (~np.isnan(r)) & (r >= range_min) & np.isfinite(a)
        if not valid.any():
            raise ScanError(f"no valid beam among {r.size} (all NaN, -inf or below range_min {range_min} m)")
        r = np.minimum(r[valid], range_max)  # +inf and beyond -> max reading
        lx, ly, lyaw = (float(v) for v in laser_pose)
        return cls(r, a[valid] + lyaw, range_max, (lx, ly))

    def subsample(self, max_beams):
        """At most ``max_beams`` beams evenly spread over the scan (ROS amcl ``laser_max_beams``)."""
        k = self.ranges.size
        if max_beams <= 0 or k <= max_beams:
            return self
        if max_beams == 1:
            idx = np.array([k // 2])
        else:
            idx = np.round(np.arange(max_beams) * ((k - 1) / (max_beams - 1))).astype(np.int64)
        return Scan(self.ranges[idx], self.angles[idx], self.range_max, self.origin)

    def select(self, keep):
        """The scan with only the beams where ``keep`` (K,) is true."""
        keep = np.asarray(keep, dtype=bool)
        return self if keep.all() else Scan(self.ranges[keep], self.angles[keep], self.range_max, self.origin)

    def beam_origins(self, particles):
        """World (x, y) of the laser and world beam angles for each particle: (N,), (N,), (N, K)."""
        p = np.asarray(particles, dtype=np.float64)
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        lx, ly = self.origin
        return p[:, 0] + c * lx - s * ly, p[:, 1] + s * lx + c * ly, p[:, 2:3] + self.angles[None, :]
