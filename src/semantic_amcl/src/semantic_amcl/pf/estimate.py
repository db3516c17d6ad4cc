"""The pose estimate of a particle set: weighted mean and covariance of its best cluster.

Like ROS amcl (``pf_cluster_stats`` + "the hypothesis with the highest weight"): particles are
binned in the KLD histogram (0.5 m x 0.5 m x 10 deg), adjacent occupied bins (26-neighbourhood,
heading wrapping around) form clusters, and the estimate is the weighted mean of the cluster
with the largest total weight. During global localisation the cloud holds several clusters and
the mean of *all* particles would sit between them, in a wall; the best cluster's mean is a pose
the robot can be at. ``estimate_from="all"`` gives the mean of every particle instead.

Mean heading = circular weighted mean atan2(sum w sin, sum w cos). Covariance = weighted
covariance of (x, y, heading residual wrapped to [-pi, pi)), full 3 x 3 (amcl leaves the
x-heading and y-heading terms at 0 and uses -2 ln R for the heading variance).
"""
from dataclasses import dataclass
import math

import numpy as np

from birs_planner.grid.morphology import connected_components

from .kld import bin_keys


@dataclass(frozen=True)
class PoseEstimate:
    mean: np.ndarray  #: (3,) x, y, yaw
    cov: np.ndarray  #: (3, 3)
    weight: float  #: total normalised weight of the particles the estimate is made of
    n_clusters: int  #: clusters in the whole set


def weighted_mean_cov(poses, weights):
    """(mean (3,), cov (3, 3)) of poses (N, 3) with weights (N,) (normalised inside)."""
    p = np.asarray(poses, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    total = w.sum()
    w = w / total if total > 0 else np.full(w.shape, 1.0 / max(w.size, 1))
    mean = np.empty(3)
    mean[:2] = w @ p[:, :2]
    mean[2] = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
    d = p - mean
    d[:, 2] = (d[:, 2] + math.pi) % (2 * math.pi) - math.pi
    cov = (d * w[:, None]).T @ d
    return mean, 0.5 * (cov + cov.T)


def cluster_labels(poses, bin_xy=0.5, bin_yaw=math.radians(10.0)):
    """(labels (N,), n_clusters): connected components of occupied histogram bins."""
    p = np.asarray(poses, dtype=np.float64)
    if p.shape[0] == 0:
        return np.zeros(0, dtype=np.int64), 0
    keys = bin_keys(p, bin_xy, bin_yaw)
    uniq, inverse = np.unique(keys, return_inverse=True)
    n_yaw = int(math.ceil(2 * math.pi / bin_yaw - 1e-9))
    ix = (uniq >> 28) & ((1 << 21) - 1)
    iy = (uniq >> 7) & ((1 << 21) - 1)
    ia = uniq & 127
    src, dst = [], []  # connected_components adds each bin's own edge
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for da in (-1, 0, 1):
                if dx == dy == da == 0:
                    continue
                nk = ((ix + dx) << 28) | ((iy + dy) << 7) | ((ia + da) % n_yaw)
                pos = np.minimum(np.searchsorted(uniq, nk), uniq.size - 1)
                found = uniq[pos] == nk
                src.append(np.flatnonzero(found))
                dst.append(pos[found])
    bin_label, n = connected_components(uniq.size, np.concatenate(src), np.concatenate(dst))
    return bin_label[inverse], n


def estimate_pose(poses, weights, estimate_from="best_cluster", bin_xy=0.5, bin_yaw=math.radians(10.0)):
    """:class:`PoseEstimate` of a particle set (see module docstring)."""
    p = np.asarray(poses, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum() if w.sum() > 0 else np.full(w.shape, 1.0 / max(w.size, 1))
    labels, n = cluster_labels(p, bin_xy, bin_yaw)
    if estimate_from == "all" or n <= 1:
        mean, cov = weighted_mean_cov(p, w)
        return PoseEstimate(mean, cov, float(w.sum()), n)
    if estimate_from != "best_cluster":
        raise ValueError(f"estimate_from must be best_cluster or all, got {estimate_from!r}")
    totals = np.bincount(labels, weights=w, minlength=n)
    best = int(np.argmax(totals))
    sel = labels == best
    mean, cov = weighted_mean_cov(p[sel], w[sel])
    return PoseEstimate(mean, cov, float(totals[best]), n)
