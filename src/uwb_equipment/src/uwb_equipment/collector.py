"""Per-anchor collection of (tag position, range) samples until the geometry can locate it.

The locator node feeds every UWB range, with the tag position at its time stamp, into a
:class:`RangeCollector`. Each anchor keeps the samples whose positions are at least
``min_spacing`` apart (the paper's 10 cm rule); once it holds ``min_positions`` of them
spread in two dimensions it is *ready* and can be solved with
:func:`uwb_equipment.trilateration.locate_beacon_with_covariance`.

A fleet: each sample remembers the robot whose tag measured it, so an estimate can say which
robots' ranges located the anchor (:attr:`AnchorEstimate.robots`; a lone robot is "").

Run this file to feed a simulated drive past two anchors into a collector.
"""
from collections import deque
from dataclasses import dataclass, field, replace
import math

import numpy as np

from uwb_equipment.survey import SpacingFilter, select_positions
from uwb_equipment.trilateration import (BeaconFit, GeometryLimits, geometry_problem,
                                         locate_beacon_with_covariance)


@dataclass(frozen=True)
class CollectorParams:
    """How samples are kept and when an anchor is ready to be located."""

    #: Smallest distance between two kept tag positions of one anchor (m); the paper's 10 cm.
    min_spacing: float = 0.10
    #: Kept positions needed before an anchor is solved; the paper uses 70.
    min_positions: int = 70
    #: Most positions kept per anchor; the oldest are dropped beyond it (bounds memory when the
    #: robot drives a long straight corridor that never gives a good geometry).
    max_positions: int = 2000
    #: The geometry an anchor's positions need; ``min_positions`` here is the solver's floor.
    limits: GeometryLimits = field(default_factory=GeometryLimits)


@dataclass(frozen=True)
class AnchorEstimate:
    """An anchor located from some of its samples, and who measured them."""

    fit: BeaconFit
    #: Sorted names of the robots whose ranges the fit used; () when only a lone (unnamed) robot's.
    robots: tuple


class AnchorSamples:
    """The kept samples of one anchor: rows (x, y, z_tag, range, robot) in arrival order."""

    def __init__(self, params):
        self.params = params
        self._rows = deque()
        self._spacing = SpacingFilter(params.min_spacing)

    def __len__(self):
        return len(self._rows)

    def add(self, x, y, z, measured_range, robot=""):
        """Keep the sample if its position is new enough; True when kept."""
        if not self._spacing.far_enough(x, y):
            return False
        if len(self._rows) >= self.params.max_positions:
            old = self._rows.popleft()
            self._spacing.remove(old[0], old[1])
        self._rows.append((x, y, z, measured_range, robot))
        self._spacing.add(x, y)
        return True

    def rows(self):
        """(N, 4) array of x, y, z_tag, range."""
        return np.asarray([row[:4] for row in self._rows], dtype=float).reshape(-1, 4)

    def robots_at(self, positions):
        """Sorted names of the robots that measured the samples at ``positions`` (rows starting
        x, y, taken from :meth:`rows`); the lone robot's "" is left out. Kept positions are at least
        min_spacing apart, so a position names exactly one sample."""
        robot_at = {(row[0], row[1]): row[4] for row in self._rows}
        return tuple(sorted({robot_at[(float(x), float(y))] for x, y in positions[:, :2]} - {""}))

    def clear(self):
        self._rows.clear()
        self._spacing.clear()


class RangeCollector:
    """Samples of every anchor heard, keyed by anchor id."""

    def __init__(self, params=CollectorParams()):
        if params.min_positions < params.limits.min_positions:
            raise ValueError(f"min_positions must be at least {params.limits.min_positions}, "
                             f"got {params.min_positions}")
        if params.max_positions < params.min_positions:
            raise ValueError(f"max_positions ({params.max_positions}) must be at least "
                             f"min_positions ({params.min_positions})")
        self.params = params
        self._anchors = {}

    def add(self, anchor_id, x, y, z, measured_range, robot=""):
        """Add one range (m) measured with ``robot``'s tag at (x, y, z) ("" = the lone robot);
        True when the sample is kept.

        Raises ValueError for an empty anchor id, a non-finite position, or a non-finite or
        negative range, so the caller can log what was wrong with the measurement.
        """
        if not anchor_id:
            raise ValueError("empty anchor id")
        values = (x, y, z, measured_range)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"anchor {anchor_id}: non-finite sample (x, y, z, range) = {values}")
        if measured_range < 0:
            raise ValueError(f"anchor {anchor_id}: negative range {measured_range}")
        samples = self._anchors.get(anchor_id)
        if samples is None:
            samples = self._anchors[anchor_id] = AnchorSamples(self.params)
        return samples.add(float(x), float(y), float(z), float(measured_range), str(robot))

    def anchors(self):
        return sorted(self._anchors)

    def count(self, anchor_id):
        samples = self._anchors.get(anchor_id)
        return len(samples) if samples else 0

    def problem(self, anchor_id, min_positions=None):
        """Why ``anchor_id`` cannot be solved yet (one sentence), or None when it is ready."""
        needed = self.params.min_positions if min_positions is None else min_positions
        needed = max(needed, self.params.limits.min_positions)
        if self.count(anchor_id) < needed:
            return f"anchor {anchor_id}: {self.count(anchor_id)} of {needed} positions collected"
        limits = replace(self.params.limits, min_positions=needed)
        problem = geometry_problem(self._anchors[anchor_id].rows()[:, :2], limits)
        return f"anchor {anchor_id}: {problem}" if problem else None

    def ready(self, anchor_id, min_positions=None):
        return self.problem(anchor_id, min_positions) is None

    def estimate(self, anchor_id, anchor_z, count=None, loss="linear", f_scale=0.3):
        """Locate ``anchor_id`` at height ``anchor_z`` from ``count`` of its kept samples taken
        evenly along the path (all when None); an :class:`AnchorEstimate`. Raises ValueError as
        :func:`locate_beacon_with_covariance` does (e.g. colinear positions)."""
        samples = self._anchors.get(anchor_id)
        if not samples:
            raise ValueError(f"anchor {anchor_id}: no ranges collected")
        rows = select_positions(samples.rows(), self.params.min_spacing, count)
        fit = locate_beacon_with_covariance(rows[:, :3], rows[:, 3], anchor_z, loss, f_scale=f_scale,
                                            limits=self.params.limits)
        return AnchorEstimate(fit=fit, robots=samples.robots_at(rows))

    def solve(self, anchor_id, anchor_z, count=None, loss="linear", f_scale=0.3):
        """The :class:`BeaconFit` of :meth:`estimate`."""
        return self.estimate(anchor_id, anchor_z, count, loss, f_scale).fit

    def clear(self, anchor_id=None):
        """Forget the samples of one anchor (after it was located), or of all."""
        if anchor_id is None:
            self._anchors.clear()
        elif anchor_id in self._anchors:
            self._anchors[anchor_id].clear()


def main():
    rng = np.random.default_rng(0)
    anchors = {"id34": (6.62, 1.44, 1.66), "id38": (3.52, -2.72, 1.86)}
    collector = RangeCollector()
    s = np.linspace(0.0, 1.0, 600)  # the robot drives a winding path, ranging 600 times
    path = np.column_stack([0.5 + 4.5 * s, 1.2 * np.sin(3 * np.pi * s)])
    for k, (x, y) in enumerate(path):
        for anchor_id, (ax, ay, az) in anchors.items():
            r = math.dist((x, y, 0.78), (ax, ay, az)) + rng.normal(0.0, 0.1)
            collector.add(anchor_id, x, y, 0.78, r)
            if collector.ready(anchor_id):
                fit = collector.solve(anchor_id, az)
                err = math.dist(fit.xy, (ax, ay))
                print(f"sample {k}: {anchor_id} located at ({fit.xy[0]:.2f}, {fit.xy[1]:.2f}), error {err:.3f} m")
                collector.clear(anchor_id)
    for anchor_id in collector.anchors():
        print(collector.problem(anchor_id) or f"anchor {anchor_id}: ready")


if __name__ == "__main__":
    main()
