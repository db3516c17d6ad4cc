"""Beam measurement model: a mixture of four densities per beam (Probabilistic Robotics table 6.1).

For a measured range ``z`` and the range ``z*`` the (class-aware) ray caster expects from the
particle's pose, ROS amcl's ``AMCLLaser::BeamModel`` computes per beam::

    pz  = z_hit  * exp(-(z - z*)^2 / (2 sigma_hit^2))          measurement noise around z*
    pz += z_short * lambda_short * exp(-lambda_short * z)       if z < z*: unexpected obstacle
    pz += z_max                                                  if z >= range_max: no return
    pz += z_rand / range_max                                     if z < range_max: random reading

(amcl's Gaussian is not normalised, so its peak is z_hit; we keep amcl's numbers so its
parameters mean the same here). The beams of a scan are then combined into one particle
weight, see :func:`combine_beams`:

* ``cube_sum`` (ROS amcl): ``w = 1 + sum(pz^3)``. Not a probability, but robust: one bad
  beam (a person, a map error) cannot zero a good particle, and the weights of good and
  bad particles differ by ~K, not by e^K, so a cloud does not collapse on one particle;
* ``product`` (the paper's equation, Probabilistic Robotics): ``w = prod(pz)``, computed as
  ``sum(log pz)``. Sharper, and overconfident when beams are correlated.

Everything is returned as log weights so either combination can be normalised safely.
"""
from dataclasses import dataclass
import math

import numpy as np

COMBINATIONS = ("cube_sum", "product")


@dataclass(frozen=True)
class BeamModelParams:
    """ROS amcl ``laser_*`` parameters of the beam model (defaults = amcl's)."""

    z_hit: float = 0.95  #: ``laser_z_hit``: weight of the Gaussian around the expected range
    z_short: float = 0.1  #: ``laser_z_short``: weight of the exponential of unexpected obstacles
    z_max: float = 0.05  #: ``laser_z_max``: weight of max-range (no return) readings
    z_rand: float = 0.05  #: ``laser_z_rand``: weight of uniform random readings
    sigma_hit: float = 0.2  #: ``laser_sigma_hit``: std dev (m) of the Gaussian
    lambda_short: float = 0.1  #: ``laser_lambda_short``: rate (1/m) of the exponential
    combination: str = "cube_sum"  #: ``laser_beam_combination``: cube_sum (amcl) or product (the paper)

    def __post_init__(self):
        for name in ("z_hit", "z_short", "z_max", "z_rand"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"laser_{name} must be a finite number >= 0, got {v}")
        if self.z_hit + self.z_short + self.z_max + self.z_rand <= 0:
            raise ValueError("laser_z_hit + laser_z_short + laser_z_max + laser_z_rand must be > 0")
        if not (self.sigma_hit > 0 and math.isfinite(self.sigma_hit)):
            raise ValueError(f"laser_sigma_hit must be > 0, got {self.sigma_hit}")
        if not (self.lambda_short > 0 and math.isfinite(self.lambda_short)):
            raise ValueError(f"laser_lambda_short must be > 0, got {self.lambda_short}")
        if self.combination not in COMBINATIONS:
            raise ValueError(f"laser_beam_combination must be one of {', '.join(COMBINATIONS)}, got {self.combination!r}")


def beam_probabilities(measured, expected, range_max, params):
    """Per-beam mixture value ``pz`` (N, K) of measured ranges (K,) given expected ranges (N, K)."""
    z = np.asarray(measured, dtype=np.float64)[None, :]
    zs = np.asarray(expected, dtype=np.float64)
    d = z - zs
    pz = params.z_hit * np.exp(d * d * (-0.5 / params.sigma_hit ** 2))
    short = params.z_short * params.lambda_short * np.exp(-params.lambda_short * z)
    pz += np.where(d < 0, short, 0.0)
    is_max = z >= range_max
    pz += np.where(is_max, params.z_max, params.z_rand / range_max)
    return pz


#: The per-beam value that leaves a combination unchanged: a beam a model skips (the likelihood
#: field's max readings) takes it, so that the values of any subset of beams combine alone.
NEUTRAL_VALUE = {"cube_sum": 0.0, "product": 1.0}


def combine_beams(pz, combination):
    """Log weight (N,) of per-beam values (N, K): ``cube_sum`` or ``product`` (see module docstring)."""
    if combination == "cube_sum":
        return np.log1p(np.sum(pz * pz * pz, axis=1))
    if combination == "product":
        return np.sum(np.log(np.maximum(pz, 1e-300)), axis=1)
    raise ValueError(f"unknown beam combination {combination!r}")


def expected_ranges(caster, ox, oy, angles, range_max):
    """The ranges a beam model expects: where each ray enters its first blocking cell, plus half a
    cell, at most ``range_max``.

    A blocking cell says a surface lies somewhere inside it, not on its near edge: a grid built
    from scans marks the cell a reading ended in, and the BIM rasteriser marks every cell a wall's
    outline crosses (grid.py), so in both the surface is on average half a cell past the edge the
    ray enters by. Without the half cell the predicted walls are too close and the estimate sits
    ~1 cm behind the truth along the heading on 0.05 m maps (bench/amcl_real.py); ROS amcl, which
    casts to cell centres, gets the same half cell on average."""
    expected = caster.cast(ox, oy, angles, range_max)
    half = 0.5 * float(caster.smap.resolution)
    return np.where(expected < range_max, np.minimum(expected + half, range_max), expected)


def beam_values(caster, particles, scan, params):
    """Per-beam values ``pz`` (N, K) of every particle for a :class:`~semantic_amcl.sensors.scan.Scan`."""
    ox, oy, angles = scan.beam_origins(particles)
    expected = expected_ranges(caster, ox[:, None], oy[:, None], angles, scan.range_max)
    return beam_probabilities(scan.ranges, expected, scan.range_max, params)


def beam_log_weights(caster, particles, scan, params):
    """Log weight (N,) of every particle for a :class:`~semantic_amcl.sensors.scan.Scan`."""
    return combine_beams(beam_values(caster, particles, scan, params), params.combination)
