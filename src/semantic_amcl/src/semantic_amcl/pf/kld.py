"""KLD-sampling: how many particles the belief needs (Fox 2003; Probabilistic Robotics table 8.4).

With k histogram bins occupied by the particles, the number of samples for which the
K-L divergence between the sample-based and the true (binned) posterior stays below
``kld_err`` with probability ``1 - delta`` is (Wilson-Hilferty approximation of chi^2)::

    n = (k - 1) / (2 err) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) * z)^3

ROS amcl (``pf_resample_limit``) plugs ``kld_z`` (default 0.99) straight in as ``z``, the
standard-normal quantile z_{1-delta}; we do the same, so amcl's parameters give amcl's particle
counts (0.99 as a quantile means delta ~ 0.16; use 2.33 for a true 99 %). The histogram is
amcl's kd-tree's: 0.5 m x 0.5 m x 10 deg bins.
"""
import math

import numpy as np


def kld_sample_count(k, err, z, min_particles, max_particles):
    """Particles needed for ``k`` occupied bins (array or scalar), clamped to [min, max]."""
    k = np.asarray(k, dtype=np.float64)
    km1 = np.maximum(k - 1.0, 1.0)
    b = 2.0 / (9.0 * km1)
    n = np.ceil(km1 / (2.0 * err) * (1.0 - b + np.sqrt(b) * z) ** 3)
    n = np.where(k <= 1, max_particles, n)  # amcl: one bin says nothing, keep the maximum
    return np.clip(n, min_particles, max_particles).astype(np.int64)


def bin_keys(poses, bin_xy=0.5, bin_yaw=math.radians(10.0)):
    """One int64 key per pose for its (x, y, yaw) histogram bin."""
    p = np.asarray(poses, dtype=np.float64)
    ix = np.floor(p[:, 0] / bin_xy).astype(np.int64)
    iy = np.floor(p[:, 1] / bin_xy).astype(np.int64)
    ia = np.floor(np.mod(p[:, 2], 2 * math.pi) / bin_yaw).astype(np.int64)
    return ((ix + (1 << 20)) << 28) | ((iy + (1 << 20)) << 7) | ia  # 21 + 21 + 7 bits


def occupied_bins(poses, bin_xy=0.5, bin_yaw=math.radians(10.0)):
    return int(np.unique(bin_keys(poses, bin_xy, bin_yaw)).size)


def kld_prefix_length(keys, err, z, min_particles, max_particles):
    """Length of the shortest prefix of ``keys`` (bins of samples in draw order) that is enough.

    amcl draws samples one at a time and stops as soon as the count exceeds the limit for
    the bins seen so far; this is the same rule, vectorised: bins seen after i samples
    = cumulative count of first occurrences. One difference: amcl's limit for a single bin is
    max_particles (the formula is 0 there), so a set that collapsed into one bin -- the
    tightest possible -- is drawn at the *maximum* size; we keep min_particles of it."""
    keys = np.asarray(keys)
    n = keys.size
    if n == 0:
        return 0
    _, first = np.unique(keys, return_index=True)
    new = np.zeros(n, dtype=np.int64)
    new[first] = 1
    seen = np.cumsum(new)
    if seen[-1] <= 1:
        return min(n, int(min_particles))
    limit = kld_sample_count(seen, err, z, min_particles, max_particles)
    count = np.arange(1, n + 1)
    ok = np.flatnonzero((count >= limit) & (count >= min_particles))
    return int(ok[0] + 1) if ok.size else n
