"""Log-odds occupancy: the BIM grid as the prior, the clamped Bayes update, and back to a map.

The occupancy of cell m_i after the scans z_1..z_t is kept as log-odds (Probabilistic Robotics,
eq. 9.7; OctoMap, Hornung et al. 2013, eq. 2-3)::

    L(m_i | z_1:t) = L(m_i | z_1:t-1) + L(m_i | z_t)          L(p) = log(p / (1 - p))

where L(m_i | z_t) is ``l_hit`` for the cell a beam ends in and ``l_miss`` for a cell it crosses
(the inverse sensor model, :mod:`bim_map_merge.inverse_sensor_model`). Unlike the textbook form
the prior L0 is *not* subtracted at each step: the BIM is the starting state of the filter, as in
OctoMap, and the result is clamped to [L(clamp_min), L(clamp_max)] after every update so a cell
that changes on site can change back within a bounded number of scans (OctoMap, section 3.2).
"""
from dataclasses import dataclass
import math

import numpy as np

FREE, OCCUPIED, UNKNOWN = 0, 100, -1


def logit(p):
    """L(p) = log(p / (1 - p)); arrays welcome."""
    p = np.asarray(p, dtype=np.float64)
    return np.log(p / (1.0 - p))


def probability(log_odds):
    """Inverse of :func:`logit`: p = 1 - 1 / (1 + exp(L))."""
    return 1.0 - 1.0 / (1.0 + np.exp(np.asarray(log_odds, dtype=np.float64)))


@dataclass(frozen=True)
class LogOddsParams:
    """Inverse sensor model probabilities, clamping and the BIM prior (all probabilities in (0, 1)).

    Defaults of the update are OctoMap's (Hornung et al. 2013, section 5.1): a hit raises the
    log-odds by L(0.7) = +0.85, a miss lowers it by L(0.4) = -0.41, and a cell never leaves
    [0.12, 0.97]. With the prior below a BIM-free cell (L(0.2) = -1.39) becomes occupied (p > 0.5)
    after 2 hits and a BIM wall (L(0.8) = +1.39) free after 4 misses.
    """

    #: p(m_i | z_t) for the cell a beam ends in (OctoMap "prob_hit").
    p_hit: float = 0.7
    #: p(m_i | z_t) for a cell a beam passes through (OctoMap "prob_miss").
    p_miss: float = 0.4
    #: Lower clamp of the occupancy (OctoMap "clamping_thres_min").
    clamp_min: float = 0.12
    #: Upper clamp of the occupancy (OctoMap "clamping_thres_max").
    clamp_max: float = 0.97
    #: Prior of a cell the BIM says is free: low, but not certain (furniture is not in the model).
    prior_free: float = 0.2
    #: Prior of a cell the BIM says is occupied (walls, columns, doors, glass...).
    prior_occupied: float = 0.8
    #: Prior of a cell the BIM says nothing about (outside the building, or no BIM at all).
    prior_unknown: float = 0.5
    #: Output: p >= occupied_threshold is published as occupied (100).
    occupied_threshold: float = 0.65
    #: Output: p <= free_threshold is published as free (0); in between is unknown (-1).
    #: Above prior_free so that untouched BIM free space stays free (map_saver writes free < 0.25).
    free_threshold: float = 0.25

    def __post_init__(self):
        for name in ("p_hit", "p_miss", "clamp_min", "clamp_max", "prior_free", "prior_occupied",
                     "prior_unknown", "occupied_threshold", "free_threshold"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < v < 1.0):
                raise ValueError(f"LogOddsParams.{name} must be a probability in (0, 1), got {v!r}")
        if not self.p_hit > 0.5:
            raise ValueError(f"LogOddsParams.p_hit must be > 0.5 (a hit is evidence of occupancy), got {self.p_hit}")
        if not self.p_miss < 0.5:
            raise ValueError(f"LogOddsParams.p_miss must be < 0.5 (a miss is evidence of free space), got {self.p_miss}")
        if not self.clamp_min < self.clamp_max:
            raise ValueError(f"LogOddsParams: clamp_min {self.clamp_min} must be < clamp_max {self.clamp_max}")
        if not self.free_threshold < self.occupied_threshold:
            raise ValueError(f"LogOddsParams: free_threshold {self.free_threshold} must be < "
                             f"occupied_threshold {self.occupied_threshold}")

    @property
    def l_hit(self):
        return math.log(self.p_hit / (1.0 - self.p_hit))

    @property
    def l_miss(self):
        return math.log(self.p_miss / (1.0 - self.p_miss))

    @property
    def l_min(self):
        return math.log(self.clamp_min / (1.0 - self.clamp_min))

    @property
    def l_max(self):
        return math.log(self.clamp_max / (1.0 - self.clamp_max))


def prior_log_odds(occupancy, params=LogOddsParams()):
    """BIM occupancy (int8: 0 free, 100 occupied, -1 unknown, 1..99 percent) -> float32 log-odds.

    Free (< 50) cells get L(prior_free), occupied (>= 50) L(prior_occupied), unknown L(prior_unknown);
    the priors are clamped like any other value.
    """
    occ = np.asarray(occupancy)
    prior = np.full(occ.shape, logit(params.prior_unknown), dtype=np.float32)
    prior[(occ >= 0) & (occ < 50)] = logit(params.prior_free)
    prior[occ >= 50] = logit(params.prior_occupied)
    return np.clip(prior, np.float32(params.l_min), np.float32(params.l_max))


def to_occupancy(log_odds, params=LogOddsParams()):
    """Trinary int8 occupancy (0 / 100 / -1) as map_server and costmaps expect it."""
    L = np.asarray(log_odds)
    out = np.full(L.shape, UNKNOWN, dtype=np.int8)
    out[L >= logit(params.occupied_threshold)] = OCCUPIED
    out[L <= logit(params.free_threshold)] = FREE
    return out
