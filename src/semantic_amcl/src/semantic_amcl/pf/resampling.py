"""Low-variance (systematic) resampling, Probabilistic Robotics table 4.4.

One random offset ``r ~ U(0, 1/M)`` and M equally spaced pointers ``r + m/M`` into the
cumulative weights: every particle of weight w is copied floor(M w) or ceil(M w) times, so
resampling a set of equal weights returns it unchanged (no loss of diversity), and the cost is
O(N + M) (one searchsorted).
"""
import numpy as np


def normalize_log_weights(log_w):
    """Normalised weights (sum 1) of log weights; uniform if all are -inf or NaN."""
    log_w = np.asarray(log_w, dtype=np.float64)
    finite = np.isfinite(log_w)
    if not finite.any():
        return np.full(log_w.shape, 1.0 / max(log_w.size, 1))
    w = np.where(finite, np.exp(log_w - np.max(log_w[finite])), 0.0)
    return w / w.sum()


def low_variance_resample(weights, m, rng):
    """Indices (m,) drawn from normalised ``weights`` (N,) by systematic resampling, in index order."""
    weights = np.asarray(weights, dtype=np.float64)
    cum = np.cumsum(weights)
    cum /= cum[-1]
    pointers = (rng.random() + np.arange(m)) / m
    return np.minimum(np.searchsorted(cum, pointers, side="right"), weights.size - 1)
