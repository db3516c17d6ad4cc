"""Close, unmapped returns (people, pallets, machines around the robot): which beams to leave out.

A beam that ends well short of the wall the map predicts was stopped by something the map does
not know. It says nothing about where the robot is, yet every laser model scores it as evidence
against the pose: the beam model's ``short`` component gives it ~1 % of a hit's value, the
likelihood field scores its end point in free space as a random reading. With the product
combination 20 such beams out of 30 lower a particle's weight by ~e^-90, the same at the true
pose as anywhere near it, so the tracked cloud looks ruled out, augmented MCL reads the fall of
the fit as a lost robot, and a pose elsewhere where walls happen to stand at those distances
takes the cloud (a crowd around a turning robot threw the filter 12-65 m away, issue 34).

The *distance filter* of Fox, Burgard & Thrun ("Markov localization for mobile robots in dynamic
environments", JAIR 11, 1999) leaves such beams out before the update: beam k is
dropped when the belief says it is, with probability above ``gamma`` (0.99 there), shorter than
the map predicts::

    P_short(k) = sum_i w_i P(z_k < z*_ik)     with z*_ik ~ N(expected range at particle i, sigma_hit)
               = sum_i w_i Phi((expected_ik - z_k) / sigma_hit)

(Probabilistic Robotics section 6.3 names the same cause, the ``short`` mixture component, and
its posterior). A reading *longer* than the map predicts, through a wall, is never dropped: an
unmapped obstacle cannot cause it, so it stays evidence that the pose is wrong (a kidnapping).
When nearly every beam would go (``max_share``, as the beam skipping of ROS amcl / Nav2's
``likelihood_field_prob`` model falls back to every beam above its ``beam_skip_error_threshold``
0.9), the pose, not the world, is more likely wrong, and no beam is dropped.

The belief is summarised by a few particles (``samples``, picked by weight without randomness),
whose expected ranges are cast for every beam: ~2 % of the beam model's own ray casting. Fox et
al.'s 0.99 was for a grid belief; over 16 particles of a turning robot it asks every one of them
to agree, and a few degrees of heading spread put a nearby wall on some beam for one of them, so
crowd beams got through and dragged the cloud (on Intel with crowds, 1 of 10 runs 1.9 m off).
0.9 lets one in ten disagree (ROS amcl's beam skipping keeps a beam only if 30 % of the particles
agree with the map, ``beam_skip_threshold``: 0.7 here dropped real beams too, clean tracking 0.57
m worst): ``bench/amcl_real.py --crowds 4``, see config/amcl.yaml.
"""
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class ClutterParams:
    #: ``laser_clutter_filter``: leave out beams the belief explains as unmapped obstacles (new; amcl: no)
    enabled: bool = True
    #: ``laser_clutter_probability``: drop a beam shorter than the map predicts with more than this
    #: probability under the belief (Fox et al.'s gamma, 0.99 there; see the module docstring)
    probability: float = 0.9
    #: ``laser_clutter_max_share``: if more than this share of the beams would be dropped, drop none
    max_share: float = 0.9
    #: ``laser_clutter_samples``: belief particles the test is made on
    samples: int = 16

    def __post_init__(self):
        if not (0.5 <= self.probability < 1.0):
            raise ValueError(f"laser_clutter_probability must be in [0.5, 1), got {self.probability}")
        if not (0.0 < self.max_share <= 1.0):
            raise ValueError(f"laser_clutter_max_share must be in (0, 1], got {self.max_share}")
        if self.samples < 1:
            raise ValueError(f"laser_clutter_samples must be >= 1, got {self.samples}")


def belief_sample(weights, k):
    """Indices of ``k`` particles standing for the belief: systematic picks on the cumulative
    weights with a fixed offset (no random numbers, so the filter's stream is not disturbed)."""
    w = np.asarray(weights, dtype=np.float64)
    c = np.cumsum(w)
    if not (c.size and c[-1] > 0):
        return np.arange(min(k, w.size))
    return np.minimum(np.searchsorted(c, (np.arange(k) + 0.5) * (c[-1] / k)), w.size - 1)


def normal_cdf(x):
    """Phi(x) of the standard normal, to 1.5e-7 (Abramowitz & Stegun 7.1.26 for erf): the AMCL
    node does not load scipy (its memory is budgeted, tests/integration/nodes/office_a_check.py)."""
    z = np.abs(np.asarray(x, dtype=np.float64)) / math.sqrt(2.0)
    t = 1.0 / (1.0 + 0.3275911 * z)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    erf = 1.0 - poly * np.exp(-z * z)
    return 0.5 * (1.0 + np.copysign(erf, x))


def short_probability(measured, expected, sigma, weights=None):
    """P_short (K,): the belief's probability that each measured range (K,) is shorter than the
    map's (expected (M, K) at M poses of weights (M,); None: equal, the poses being a sample of
    the belief, see belief_sample), with range noise ``sigma``."""
    below = normal_cdf((np.asarray(expected) - np.asarray(measured)[None, :]) / sigma)
    if weights is None:
        return below.mean(axis=0)
    w = np.asarray(weights, dtype=np.float64)
    return (w / w.sum()) @ below


def clutter_beams(measured, expected, sigma, params, weights=None):
    """Boolean mask (K,) of the beams to leave out (see the module docstring); ``weights`` as
    for short_probability."""
    p = short_probability(measured, expected, sigma, weights)
    drop = p > params.probability
    if drop.mean() > params.max_share or drop.all():
        return np.zeros_like(drop)
    return drop
