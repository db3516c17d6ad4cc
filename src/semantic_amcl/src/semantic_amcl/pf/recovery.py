"""Augmented MCL: inject random particles when the measurements stop fitting (PR table 8.3).

Two exponential averages of the measurement likelihood, a slow one and a fast one::

    w_slow += alpha_slow (w_avg - w_slow)        w_fast += alpha_fast (w_avg - w_fast)

and, at each resampling, every new particle is drawn uniformly from free space with
probability ``max(0, 1 - w_fast / w_slow)``: when the recent fit (fast) drops below the
long-run fit (slow), e.g. after a kidnapping, fresh hypotheses appear everywhere.

What is averaged is a fit of the measurement to the belief. Probabilistic Robotics uses the
mean likelihood of the particles; ROS amcl divides the sum of prior-weighted likelihoods by the
particle count (which makes it jump whenever KLD changes the count). The filter's default
(``recovery_fit: best``) is the likelihood of the *best* particle: the mean measures how spread
the cloud is as much as whether the robot is where the cloud says, so while a freshly found
hypothesis is still being narrowed down it stays low and injection goes on, destroying it (in
the kidnapped-robot test the mean never let the filter recover; the best did within ~30
updates); ``recovery_fit: mean`` is the prior-weighted mean ``sum_i w_i p(z | x_i)``. Averages are kept in log space (the product beam combination gives
likelihoods like e^-300; for it the filter feeds the *per-beam* log average, so that scans
of different content stay comparable). ``recovery_alpha_slow`` 0.001 and
``recovery_alpha_fast`` 0.1 are ROS 1 amcl's node defaults (``amcl_node.cpp``; its wiki page says 0).

ROS amcl also resets both averages after every resampling that injected anything. Since the
fast average drifts below the slow one gradually, that reset fires at the first, tiny
injection after a kidnapping and then takes the bad fit as the new normal: the robot is never
recovered (seen in the kidnapped-robot test). We reset only the fast average, to the slow one
(:meth:`AugmentedMcl.after_injection`): the long-run fit is remembered, so a robot that is
really lost gets injections again after a few updates, in pulses, while the injections of good
tracking shrink by an order of magnitude. Without any reset (Probabilistic Robotics), the best
particle's dips below its long-run fit on real logs kept 5-10 % of the particles injected during
good tracking: with the likelihood-picked candidates of the launch configuration, 1 of 5
tracking runs on the Freiburg 079 log was lost (beam product), 0 of 5 with this reset. What the reset prevented, the
random particles dragging w_avg down and so causing more of them ("spiraling off into
complete randomness"), is prevented instead by averaging over the particles resampled from
the belief only, not over the last injection's random guesses (the filter does that), and by
letting the fast average rise at once to the current fit: injection stops as soon as the
belief fits again (with the plain average it went on at 60-90 % for tens of updates and kept
destroying the recovered hypothesis), while a fit that degrades still ramps it up at
``alpha_fast``.

Injection is never off during tracking, though: the best particle's fit dips 5-10 % below its
long-run average on real logs (ROS amcl injected nothing there, its mean fit being smoother),
so some random poses are always being tried, and now and then one fits a scan better than the
truth. What keeps it from taking a tracked cloud over is probation
(:func:`confirmation_weights`), not a threshold on the averages: on the real logs the dips of
good tracking (p up to 0.55 with the product beam model) are as deep as what a kidnapping in the
sample building gives (0.1-0.3), so no threshold tells them apart, while a kidnapping rules the
old cloud out and a lucky pose does not.
"""
from dataclasses import dataclass
import math

import numpy as np


RESETS = ("fast", "none", "both")


@dataclass(frozen=True)
class RecoveryParams:
    alpha_slow: float = 0.001  #: ``recovery_alpha_slow``: rate of the long-run average (0 = off)
    alpha_fast: float = 0.1  #: ``recovery_alpha_fast``: rate of the short-run average (0 = off)
    #: ``recovery_reset``: after an injection, restart the fast average from the slow one (fast),
    #: keep both (none: Probabilistic Robotics) or forget both (both: ROS amcl)
    reset: str = "fast"

    def __post_init__(self):
        for name in ("alpha_slow", "alpha_fast"):
            v = getattr(self, name)
            if not (0.0 <= v <= 1.0):
                raise ValueError(f"recovery_{name} must be in [0, 1], got {v}")
        if self.reset not in RESETS:
            raise ValueError(f"recovery_reset must be one of {', '.join(RESETS)}, got {self.reset!r}")

    @property
    def enabled(self):
        return self.alpha_slow > 0 and self.alpha_fast > 0


class AugmentedMcl:
    """The two running averages and the injection probability they imply."""

    def __init__(self, params):
        self.params = params
        self.log_w_slow = None
        self.log_w_fast = None

    def reset(self):
        """Forget the averages (a new initial pose or global localisation)."""
        self.log_w_slow = self.log_w_fast = None

    @staticmethod
    def _blend(log_old, log_new, alpha):
        if log_old is None:
            return log_new
        if alpha >= 1.0:
            return log_new
        return float(np.logaddexp(math.log1p(-alpha) + log_old, math.log(alpha) + log_new)) if alpha > 0 else log_old

    def after_injection(self):
        """A resampling injected particles. ``reset`` fast (default): the fast average restarts
        from the slow one, so the next injection waits until the fit has fallen short of the
        long-run one again; both: amcl's reset; none: nothing."""
        if self.params.reset == "both":
            self.reset()
        elif self.params.reset == "fast" and self.log_w_slow is not None:
            self.log_w_fast = self.log_w_slow

    def update(self, log_w_avg):
        """Feed ``log(w_avg)`` of one measurement update."""
        if not math.isfinite(log_w_avg):
            return
        self.log_w_slow = self._blend(self.log_w_slow, log_w_avg, self.params.alpha_slow)
        # the fast average falls at alpha_fast but never stays below the current fit
        self.log_w_fast = max(self._blend(self.log_w_fast, log_w_avg, self.params.alpha_fast), log_w_avg)

    @property
    def injection_probability(self):
        if not self.params.enabled or self.log_w_slow is None:
            return 0.0
        return max(0.0, 1.0 - math.exp(self.log_w_fast - self.log_w_slow))


def established_collapsed(weights, young, collapsed_below):
    """Whether the scan rules the established particles out: the young (injected) ones hold all
    but less than ``collapsed_below`` of the weight."""
    young = np.asarray(young, dtype=bool)
    w = np.asarray(weights, dtype=np.float64)
    return bool(young.any()) and float(w[~young].sum()) < collapsed_below * float(w.sum())


def confirmation_weights(weights, young, max_share, hand_over=False):
    """The weights to resample from while injected hypotheses are on probation.

    ``young`` marks particles injected by augmented MCL (and their descendants) that have not yet
    survived the confirmation period. Together they may take at most ``max_share`` of the
    resampled cloud, unless ``hand_over``: the established particles have collapsed
    (:func:`established_collapsed`: the scan rules them out, a kidnapped robot) and the filter
    has seen them ruled out for several updates in a row (``recovery_collapse_updates``), the
    young ones moved by the odometry in between. One scan is not enough: a crowd around the robot
    rules the tracked pose out as well as a kidnapping does (the clutter filter, sensors.clutter,
    takes most of that away; this is the second line). Until then the tracked cloud keeps its
    share beside the newcomers, so whichever explains the next scans wins, as in
    multi-hypothesis localization.

    Why: during good tracking a random pose somewhere else now and then fits one scan better than
    the true one (a repetitive corridor, an unmapped obstacle); with a sharp beam model one
    resampling then gives it the whole cloud, and the robot is lost while it was tracked. On
    probation such a pose must keep beating the tracked cloud for the whole period before it can
    replace it; a real kidnapping rules the old cloud out at once and is not slowed down."""
    w = np.asarray(weights, dtype=np.float64)
    young = np.asarray(young, dtype=bool)
    share, established = float(w[young].sum()), float(w[~young].sum())  # (1 - share loses a tiny established share)
    total = share + established
    if hand_over or share <= max_share * total or established <= 0.0:
        return w
    out = w.copy()
    out[young] *= max_share * total / share
    out[~young] *= (1.0 - max_share) * total / established
    return out


def log_mean_likelihood(prior_weights, log_likelihood):
    """log sum_i w_i exp(log p_i) for normalised prior weights."""
    w = np.asarray(prior_weights, dtype=np.float64)
    ll = np.asarray(log_likelihood, dtype=np.float64)
    ok = (w > 0) & np.isfinite(ll)
    if not ok.any():
        return -math.inf
    m = ll[ok].max()
    return float(m + math.log(np.sum(w[ok] * np.exp(ll[ok] - m))))
