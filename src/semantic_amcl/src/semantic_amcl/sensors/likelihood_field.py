"""Likelihood-field measurement model (Probabilistic Robotics table 6.3, ROS amcl ``likelihood_field``).

Instead of casting each beam, the end point of each beam is looked up in a precomputed field
of distances to the nearest obstacle, and scored by a Gaussian of that distance plus a
uniform random-reading term (amcl's ``AMCLLaser::LikelihoodFieldModel``)::

    pz = z_hit * exp(-dist^2 / (2 sigma_hit^2)) + z_rand / range_max

Max readings are skipped (they have no end point); end points outside the map get the
field's cap, ``laser_likelihood_max_dist``. The field is class-aware: only cells the sensor
can detect count as obstacles (:func:`~semantic_amcl.map.distance_to_blocking`), so a lidar end
point beside a glass wall is not "explained" by the glass. Beams are combined with the same
``cube_sum`` / ``product`` rule as the beam model.

Cheaper than ray casting (one lookup per beam) and smooth, but it ignores what a beam passed
through: it cannot tell that a glass wall *should not* have produced a return, only the beam
model (which predicts the range) can.
"""
from dataclasses import dataclass
import math

import numpy as np

from .beam_model import COMBINATIONS, NEUTRAL_VALUE, combine_beams


@dataclass(frozen=True)
class LikelihoodFieldParams:
    """ROS amcl ``laser_*`` parameters of the likelihood-field model (defaults = amcl's)."""

    z_hit: float = 0.95  #: ``laser_z_hit``
    z_rand: float = 0.05  #: ``laser_z_rand``
    sigma_hit: float = 0.2  #: ``laser_sigma_hit`` (m)
    max_dist: float = 2.0  #: ``laser_likelihood_max_dist`` (m): distance field cap
    combination: str = "cube_sum"  #: ``laser_beam_combination``

    def __post_init__(self):
        if not (self.sigma_hit > 0 and math.isfinite(self.sigma_hit)):
            raise ValueError(f"laser_sigma_hit must be > 0, got {self.sigma_hit}")
        if not (self.max_dist > 0 and math.isfinite(self.max_dist)):
            raise ValueError(f"laser_likelihood_max_dist must be > 0, got {self.max_dist}")
        if not (self.z_hit >= 0 and self.z_rand >= 0 and self.z_hit + self.z_rand > 0):
            raise ValueError("laser_z_hit and laser_z_rand must be >= 0 and not both 0")
        if self.combination not in COMBINATIONS:
            raise ValueError(f"laser_beam_combination must be one of {', '.join(COMBINATIONS)}")


class LikelihoodField:
    """The distance field of one SensorMap, with the lookup of end points."""

    def __init__(self, smap, max_dist):
        from ..map.distance_field import distance_to_blocking
        self.smap = smap
        self.max_dist = float(max_dist)
        self.dist = distance_to_blocking(smap, max_dist).ravel()
        self.height, self.width = smap.shape

    def distance_at(self, x, y):
        """Distance (m) to the nearest detectable obstacle at world points (x, y); the cap outside the map."""
        gx, gy = self.smap.to_grid_units(x, y)
        with np.errstate(invalid="ignore"):
            col, row = np.floor(gx), np.floor(gy)
            inside = (col >= 0) & (col < self.width) & (row >= 0) & (row < self.height)
        flat = np.where(inside, row * self.width + col, 0).astype(np.int64)
        return np.where(inside, self.dist.take(flat), self.max_dist)


def likelihood_field_values(field, particles, scan, params):
    """Per-beam values ``pz`` (N, K) of every particle for a Scan; max readings are skipped: they
    take the combination's neutral value (beam_model.NEUTRAL_VALUE)."""
    n = np.asarray(particles).shape[0]
    pz = np.full((n, len(scan)), NEUTRAL_VALUE[params.combination])
    keep = ~scan.is_max
    if not keep.any():
        return pz
    ox, oy, angles = scan.beam_origins(particles)
    r = scan.ranges[keep][None, :]
    a = angles[:, keep]
    d = field.distance_at(ox[:, None] + r * np.cos(a), oy[:, None] + r * np.sin(a))
    pz[:, keep] = params.z_hit * np.exp(d * d * (-0.5 / params.sigma_hit ** 2)) + params.z_rand / scan.range_max
    return pz


def likelihood_field_log_weights(field, particles, scan, params):
    """Log weight (N,) of every particle for a Scan (max readings skipped)."""
    return combine_beams(likelihood_field_values(field, particles, scan, params), params.combination)
