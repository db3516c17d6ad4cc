"""The paper's UWB validation setup, simulated: four anchors in a lab, a Jackal with a Pozyx
tag at 0.78 m driving a winding path, and a Pozyx-like model of the errors.

Error model (:class:`PozyxNoise`), per detection (one anchor, one drive):

* every range gets Gaussian noise of ``range_sigma`` (Pozyx's datasheet accuracy, ~10 cm);
* a fraction of ranges are non-line-of-sight: the direct path is blocked and the first
  arriving path is longer, so they carry a *positive* bias drawn from an exponential
  distribution of mean ``nlos_bias_mean``. The fraction is ``nlos_fraction`` for anchors in
  line of sight (multipath) and ``occluded_nlos_fraction`` for anchors listed in ``occluded``
  (id36 is partially occluded by a 1.65 m desk in the paper);
* the robot's own position, which the solver takes as the tag's, is wrong by an offset that
  is constant over one drive (a localisation bias of ``robot_offset_sigma`` per axis) plus an
  independent jitter of ``robot_jitter_sigma`` per position. The offset moves the located
  beacon by the same amount, whatever the solver: it dominates the error once 70 ranges have
  averaged the ranging noise down.

Run this file for one simulated detection of each anchor.
"""
from dataclasses import asdict, dataclass
import math
from typing import Tuple

import numpy as np

from uwb_equipment.survey import select_positions

#: Anchors of the paper's lab test (table "Test setup: UWB anchors positions"): id -> (x, y, z), m.
PAPER_ANCHORS = {
    "id34": (6.62, 1.44, 1.66),
    "id36": (-1.11, 1.61, 1.68),
    "id38": (3.52, -2.72, 1.86),
    "id40": (4.40, 2.65, 1.87),
}
#: Height of the Pozyx tag on the Jackal, m.
TAG_HEIGHT = 0.78
#: The paper's detection errors over 20 runs x 4 anchors (table "UWB-beacons detection errors"), m.
PAPER_ERRORS = {"x": {"mean": 0.119, "min": 0.0116, "max": 0.489},
                "y": {"mean": 0.115, "min": 0.0119, "max": 0.638}}


@dataclass(frozen=True)
class PozyxNoise:
    """Errors of one simulated detection (see the module docstring)."""

    #: Standard deviation of the line-of-sight ranging noise, m (Pozyx datasheet: 10 cm).
    range_sigma: float = 0.10
    #: Fraction of non-line-of-sight ranges for an anchor in line of sight (multipath).
    nlos_fraction: float = 0.02
    #: Fraction of non-line-of-sight ranges for an occluded anchor.
    occluded_nlos_fraction: float = 0.30
    #: Mean of the exponential positive bias of a non-line-of-sight range, m.
    nlos_bias_mean: float = 0.40
    #: Anchors partially occluded (by the 1.65 m desk of the paper's lab).
    occluded: Tuple[str, ...] = ("id36",)
    #: Standard deviation per axis of the robot's localisation bias, constant over one drive, m.
    robot_offset_sigma: float = 0.12
    #: Standard deviation per axis of the robot's position error at each position, m.
    robot_jitter_sigma: float = 0.02

    def describe(self):
        occluded = ", ".join(self.occluded) or "none"
        return (f"ranges: Gaussian sigma {self.range_sigma:g} m; NLOS {100 * self.nlos_fraction:g} % "
                f"({100 * self.occluded_nlos_fraction:g} % for occluded {occluded}) with a positive "
                f"exponential bias of mean {self.nlos_bias_mean:g} m; robot position: per-run offset "
                f"sigma {self.robot_offset_sigma:g} m + per-position jitter sigma "
                f"{self.robot_jitter_sigma:g} m per axis")

    def to_dict(self):
        d = asdict(self)
        d["occluded"] = list(self.occluded)
        return d


def winding_path(start=(0.3, 0.0), length_x=5.0, amplitude=1.3, waves=1.5, step=0.03):
    """Dense (M, 2) points every ``step`` m along a sinusoid through the lab: the robot's
    true positions at the tag's ranging rate (0.3 m/s at 10 Hz gives 3 cm)."""
    s = np.linspace(0.0, 1.0, 4000)
    x = start[0] + length_x * s
    y = start[1] + amplitude * np.sin(2.0 * np.pi * waves * s)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    at = np.arange(0.0, arc[-1], step)
    return np.column_stack([np.interp(at, arc, x), np.interp(at, arc, y)])


def simulate_drive(anchor_id, anchor_xyz, noise, rng, path=None, tag_z=TAG_HEIGHT):
    """One drive ranging to one anchor: (believed tag positions (M, 3), measured ranges (M,)).

    ``path`` is the robot's true (M, 2) positions (default: :func:`winding_path` shifted by up
    to 0.2 m, since no two drives are the same).
    """
    if path is None:
        path = winding_path() + rng.uniform(-0.2, 0.2, size=2)
    m = len(path)
    true_tags = np.column_stack([path, np.full(m, tag_z)])
    ranges = np.linalg.norm(true_tags - np.asarray(anchor_xyz, dtype=float), axis=1)
    ranges = ranges + rng.normal(0.0, noise.range_sigma, m)
    fraction = noise.occluded_nlos_fraction if anchor_id in noise.occluded else noise.nlos_fraction
    nlos = rng.random(m) < fraction
    ranges[nlos] += rng.exponential(noise.nlos_bias_mean, int(nlos.sum()))
    believed = true_tags.copy()
    believed[:, :2] += rng.normal(0.0, noise.robot_offset_sigma, 2) + rng.normal(0.0, noise.robot_jitter_sigma, (m, 2))
    return believed, np.abs(ranges)  # a two-way-ranging device never reports a negative range


def simulated_survey(anchor_id, anchor_xyz, noise, rng, count=70, min_spacing=0.10):
    """Positions and ranges the locator would use: ``count`` samples at least ``min_spacing``
    apart, picked from one simulated drive. ((count, 3) positions, (count,) ranges)."""
    believed, ranges = simulate_drive(anchor_id, anchor_xyz, noise, rng)
    rows = select_positions(np.column_stack([believed, ranges]), min_spacing, count)
    return rows[:, :3], rows[:, 3]


def main():
    from uwb_equipment.trilateration import locate_beacon_with_covariance
    rng = np.random.default_rng(0)
    noise = PozyxNoise()
    print(noise.describe())
    for anchor_id, xyz in PAPER_ANCHORS.items():
        positions, ranges = simulated_survey(anchor_id, xyz, noise, rng)
        fit = locate_beacon_with_covariance(positions, ranges, xyz[2])
        print(f"{anchor_id}: truth ({xyz[0]:.2f}, {xyz[1]:.2f}), located ({fit.xy[0]:.3f}, {fit.xy[1]:.3f}) "
              f"+- ({fit.std_xy[0]:.3f}, {fit.std_xy[1]:.3f}), error {math.dist(fit.xy, xyz[:2]):.3f} m")


if __name__ == "__main__":
    main()
