"""Likelihood tempering while the filter localizes globally (adaptive annealing of the weights).

A cloud spread over a whole building holds, for a sharp laser model, almost no particle close
enough to the robot to fit its scan well: with the product of 30 beams, a pose 0.3 m and a few
degrees off scores tens of nats below one in the right spot, and one resampling then hands the
whole cloud to the few best particles of the first scan, wherever they are. If none of them is
near the robot, the true hypothesis is gone before a second scan could have confirmed it (on
the Freiburg 079 log, 5000 particles: 1 of 3 seeds converged within 150 scans).

Tempering weighs each particle by ``p(z | x)^beta`` instead of ``p(z | x)``, with the largest
``beta`` in (0, 1] that keeps the effective sample size ``1 / sum(w_i^2)`` of the new weights at
least ``ess_fraction`` of the cloud: the scan still ranks the particles, but no single scan
decides, and the evidence of several consecutive scans (several places the robot drives
through) accumulates before the cloud narrows. This is the adaptive tempering of sequential
Monte Carlo samplers (Neal 2001, annealed importance sampling; Jasra, Stephens, Doucet and
Tsagaris 2011, the ESS rule for the next temperature) and of the annealed particle filter
(Deutscher, Blake and Reid 2000), applied, as there, only while the posterior is far from the
prior. Once the cloud has converged (:func:`converged`) the filter weighs by the full
likelihood again: tracking is unchanged.
"""
import math

import numpy as np

from .resampling import normalize_log_weights


def effective_sample_size(weights):
    """1 / sum(w^2) of normalised weights: N for equal weights, 1 when one particle has them all."""
    w = np.asarray(weights, dtype=np.float64)
    return 1.0 / float(np.sum(w * w)) if w.size else 0.0


def tempering_exponent(log_prior, log_likelihood, ess_fraction, iterations=30):
    """The largest beta in (0, 1] with ESS(prior * likelihood^beta) >= ess_fraction * N
    (bisection on beta: ESS falls as beta grows), 1 when the full likelihood already keeps it."""
    log_prior = np.asarray(log_prior, dtype=np.float64)
    log_l = np.asarray(log_likelihood, dtype=np.float64)
    target = ess_fraction * log_l.size

    def ess(beta):
        with np.errstate(invalid="ignore"):  # -inf * beta stays -inf; prior -inf + anything too
            return effective_sample_size(normalize_log_weights(log_prior + beta * log_l))
    if ess_fraction <= 0 or ess(1.0) >= target:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if ess(mid) >= target:
            lo = mid
        else:
            hi = mid
    return max(lo, 1e-6)


def converged(estimate, min_weight=0.8, max_std_m=0.5):
    """Has a cloud converged on one pose: its best cluster holds ``min_weight`` of the weight and
    its position standard deviation (largest axis) is below ``max_std_m``?"""
    if estimate is None or estimate.weight < min_weight:
        return False
    largest = float(np.linalg.eigvalsh(np.asarray(estimate.cov)[:2, :2]).max())
    return math.sqrt(max(largest, 0.0)) < max_std_m
