"""Adaptive Monte Carlo localisation with a class-aware laser model (no ROS in here).

The filter is a composition of the small parts of this package, in ROS amcl's order
(``AmclNode::laserReceived``):

1. odometry moved more than ``update_min_d`` / ``update_min_a`` since the last filter update
   (or an update was requested): move every particle with the odometry motion model
   (:mod:`.sensors.odometry`);
2. leave out the beams the belief explains as close, unmapped obstacles (people, pallets: shorter
   than the map predicts at nearly every pose of the belief, :mod:`.sensors.clutter`); weight
   every particle with the laser model on the rest, ``beam`` (class-aware ray casting,
   :mod:`.sensors.beam_model`) or ``likelihood_field`` (class-aware distance field);
   poses outside free space get likelihood 0; feed the fit to augmented MCL (:mod:`.pf.recovery`);
3. every ``resample_interval`` updates: low-variance resampling (:mod:`.pf.resampling`),
   each new particle replaced with probability ``1 - w_fast / w_slow`` by a uniform
   free-space pose (or one picked by the scan among several, ``recovery_candidates``), the set
   cut to the KLD-sampling size (:mod:`.pf.kld`); injected particles and their descendants stay
   on probation for a while, holding a capped share of the cloud unless the scans of several
   updates in a row rule the established particles out (``recovery_probation_*``,
   ``recovery_collapse_*``, :func:`.pf.recovery.confirmation_weights`);
4. the estimate: weighted mean and covariance of the heaviest cluster (:mod:`.pf.estimate`).

While localizing globally (from :meth:`Amcl.global_localization` until the cloud has stayed on
one pose for ``global_confirm_updates``), the scan's likelihood is tempered so that no single
scan hands the cloud to a few particles, and a share of each resampling is scan-picked poses
(:mod:`.pf.tempering`); injected particles are not on probation then (there is no tracked pose
to protect). Tracking is not affected.

Differences from ROS amcl, all documented where they live: the update thresholds are on the
Euclidean distance travelled (amcl: on |dx| or |dy| separately); resampling after every update
(amcl: every 2nd); the beam model by default (amcl: likelihood_field); augmented MCL (on, at
amcl's node's 0.001 / 0.1) averages the likelihood of the *best* particle of the belief (``recovery_fit``;
amcl: the mean), and only its fast average is reset after an injection (see pf.recovery); it can inject
likelihood-picked poses instead of uniform ones (``recovery_candidates``,
:meth:`Amcl._injected_poses`) and keeps injected ones on probation; the beam model expects a
wall half a cell into its first blocking cell (:func:`.sensors.beam_model.expected_ranges`);
the clutter filter (``laser_clutter_*``; amcl has no such step, its ``likelihood_field_prob``
beam skipping is the nearest); unknown cells do not stop beams (but a particle must be in a free
cell, as amcl's ray casting implies); NaN / too-close readings are dropped, not turned into max readings;
``laser_max_beams`` defaults to 60 (amcl: 30).

Typical use::

    amcl = Amcl(AmclParams(), grid)           # grid: birs_planner GridMap with classes
    amcl.initialize((x, y, yaw), np.diag([0.25, 0.25, 0.07]))
    for odom_pose, scan in data:              # scan: sensors.Scan
        result = amcl.update(odom_pose, scan)
        print(result.estimate.mean)
"""
from dataclasses import dataclass, fields
import math
from typing import Optional, Tuple

import numpy as np

from .map import make_caster
from .map.sensor_map import DEFAULT_TRANSPARENT_CLASSES, SensorMap
from .pf.estimate import PoseEstimate, estimate_pose
from .pf.free_space import FreeSpaceSampler
from .pf.kld import bin_keys, kld_prefix_length
from .pf.recovery import AugmentedMcl, RecoveryParams, confirmation_weights, established_collapsed, log_mean_likelihood
from .pf.resampling import low_variance_resample, normalize_log_weights
from .pf.tempering import converged, tempering_exponent
from .sensors.beam_model import BeamModelParams, beam_values, combine_beams, expected_ranges
from .sensors.clutter import ClutterParams, belief_sample, clutter_beams
from .sensors.likelihood_field import LikelihoodField, LikelihoodFieldParams, likelihood_field_values
from .sensors.odometry import DiffDriveParams, angle_diff, sample_odometry

LASER_MODELS = ("beam", "likelihood_field")


class AmclError(RuntimeError):
    """The filter cannot run this update (no map, not initialised); the message says what is missing."""


@dataclass(frozen=True)
class AmclParams:
    """Every parameter of the filter, under its ROS amcl name. Defaults are those of ROS 1
    amcl's node (noetic ``amcl_node.cpp``, which is not always what its wiki page says) unless
    noted."""

    # -- particle filter ------------------------------------------------------------------------
    min_particles: int = 100  #: lower bound of the KLD-adapted particle count
    max_particles: int = 5000  #: upper bound, and the size of an initial or global cloud
    kld_err: float = 0.01  #: max K-L divergence between sample set and true posterior
    kld_z: float = 0.99  #: normal quantile of the KLD bound (used as amcl uses it, see pf.kld)
    kld_bin_xy: float = 0.5  #: m, KLD / cluster histogram bin (amcl's kd-tree, not a ROS param)
    kld_bin_yaw: float = math.radians(10.0)  #: rad, idem
    update_min_d: float = 0.2  #: m travelled before a filter update
    update_min_a: float = math.pi / 6.0  #: rad turned before a filter update
    resample_interval: int = 1  #: filter updates per resampling (amcl: 2)
    recovery_alpha_slow: float = 0.001  #: augmented MCL slow average rate (0 = off; amcl's node: 0.001)
    recovery_alpha_fast: float = 0.1  #: augmented MCL fast average rate (0 = off; amcl's node: 0.1)
    #: new: what an injection resets: fast (default, see pf.recovery), none (Probabilistic Robotics)
    #: or both averages (amcl)
    recovery_reset: str = "fast"
    estimate_from: str = "best_cluster"  #: best_cluster (amcl) or all
    #: what augmented MCL averages: the likelihood of the best particle of the belief (best) or
    #: the prior-weighted mean likelihood (mean, Probabilistic Robotics / amcl), see pf.recovery
    recovery_fit: str = "best"
    #: new: each particle augmented MCL injects is picked, in proportion to its likelihood for the
    #: last scan, among this many uniform free-space poses; 1 = the uniform pose itself (amcl).
    #: Pays off with the sharp product beam model (config/amcl.yaml: 10), see Amcl._injected_poses
    recovery_candidates: int = 1
    #: new: at most this many candidates per resampling (bounds the cost: 10 000 x 60 beams ~ 75 ms)
    recovery_max_candidates: int = 10000
    #: new: the best this many candidates of a resampling are first refined by a short local search
    #: (Amcl._refine) before the pick; 0 = off. Only with recovery_candidates > 1
    recovery_refine: int = 20
    #: new: injected particles and their descendants are on probation for this many resamplings
    #: (filter updates, at resample_interval 1): together they hold at most ``recovery_probation_share`` of the resampled cloud,
    #: unless the established particles' share of the weight falls below
    #: ``recovery_collapse_share`` (see pf.recovery.confirmation_weights). 0 = off (amcl).
    recovery_probation_updates: int = 20
    recovery_probation_share: float = 0.3
    recovery_collapse_share: float = 1e-9
    #: new: ... and only after this many resamplings in a row have ruled them out (1: at once)
    recovery_collapse_updates: int = 3
    #: new: while localizing globally (global_localization, until the cloud has converged), each
    #: scan's likelihood is tempered (raised to the largest power <= 1) so that the effective
    #: sample size stays at least this fraction of the cloud (see pf.tempering); 0 = off (amcl)
    global_ess_fraction: float = 0.5
    #: new: while localizing globally, this share of each resampled cloud is replaced by poses
    #: the scan picks (Amcl._injected_poses: likelihood-picked, refined), whatever augmented MCL says
    global_injection_share: float = 0.1
    #: (both global_* at 0: global localization is amcl's, and the filter behaves as it did before)
    #: new: global localization ends once the cloud has stayed converged this many updates
    global_confirm_updates: int = 10
    # -- odometry (Probabilistic Robotics table 5.6) ---------------------------------------------
    odom_alpha1: float = 0.2  #: rotation noise from rotation
    odom_alpha2: float = 0.2  #: rotation noise from translation
    odom_alpha3: float = 0.2  #: translation noise from translation
    odom_alpha4: float = 0.2  #: translation noise from rotation
    # -- laser ------------------------------------------------------------------------------------
    laser_model_type: str = "beam"  #: beam (ray casting) or likelihood_field (amcl: likelihood_field)
    laser_max_beams: int = 60  #: beams used per scan, evenly spread (amcl default 30)
    laser_min_range: float = -1.0  #: m; > 0 overrides the scan's range_min
    laser_max_range: float = -1.0  #: m; > 0 overrides the scan's range_max
    laser_z_hit: float = 0.95
    laser_z_short: float = 0.1
    laser_z_max: float = 0.05
    laser_z_rand: float = 0.05
    laser_sigma_hit: float = 0.2  #: m
    laser_lambda_short: float = 0.1  #: 1/m
    laser_likelihood_max_dist: float = 2.0  #: m, distance field cap of the likelihood field
    laser_beam_combination: str = "cube_sum"  #: cube_sum (amcl) or product (the paper), see sensors.beam_model
    #: new: leave out the beams the belief explains as unmapped obstacles: shorter than the map
    #: predicts with probability > laser_clutter_probability (Fox et al.'s distance filter), unless
    #: more than laser_clutter_max_share of the scan would go; see sensors.clutter. Not while
    #: localizing globally (a spread belief predicts nothing). False: every beam (amcl)
    laser_clutter_filter: bool = True
    laser_clutter_probability: float = 0.9
    laser_clutter_max_share: float = 0.9
    laser_clutter_samples: int = 16  #: belief particles the clutter test is made on
    #: material classes the laser sees through (new); () = class-blind, i.e. ROS amcl
    laser_transparent_classes: Tuple[str, ...] = DEFAULT_TRANSPARENT_CLASSES
    laser_range_method: str = "native"  #: ray caster: native (C), march (numpy) or reference (Python); all exact

    def __post_init__(self):
        if not (1 <= self.min_particles <= self.max_particles):
            raise ValueError(f"need 1 <= min_particles ({self.min_particles}) <= max_particles ({self.max_particles})")
        if not (self.kld_err > 0 and math.isfinite(self.kld_err)):
            raise ValueError(f"kld_err must be > 0, got {self.kld_err}")
        if not math.isfinite(self.kld_z):
            raise ValueError(f"kld_z must be a number, got {self.kld_z}")
        if not (self.kld_bin_xy > 0 and self.kld_bin_yaw > 0):
            raise ValueError("kld bins must be > 0")
        if not (self.update_min_d >= 0 and self.update_min_a >= 0):
            raise ValueError("update_min_d and update_min_a must be >= 0")
        if self.recovery_candidates < 1:
            raise ValueError(f"recovery_candidates must be >= 1, got {self.recovery_candidates}")
        if self.recovery_max_candidates < 1:
            raise ValueError(f"recovery_max_candidates must be >= 1, got {self.recovery_max_candidates}")
        if self.recovery_refine < 0:
            raise ValueError(f"recovery_refine must be >= 0, got {self.recovery_refine}")
        if self.recovery_collapse_updates < 1:
            raise ValueError(f"recovery_collapse_updates must be >= 1, got {self.recovery_collapse_updates}")
        if self.recovery_probation_updates < 0:
            raise ValueError(f"recovery_probation_updates must be >= 0, got {self.recovery_probation_updates}")
        for name in ("recovery_probation_share", "recovery_collapse_share"):
            if not (0.0 < getattr(self, name) <= 1.0):
                raise ValueError(f"{name} must be in (0, 1], got {getattr(self, name)}")
        for name in ("global_ess_fraction", "global_injection_share"):
            if not (0.0 <= getattr(self, name) <= 1.0):
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.global_confirm_updates < 1:
            raise ValueError(f"global_confirm_updates must be >= 1, got {self.global_confirm_updates}")
        if self.resample_interval < 1:
            raise ValueError(f"resample_interval must be >= 1, got {self.resample_interval}")
        if self.laser_model_type not in LASER_MODELS:
            raise ValueError(f"laser_model_type must be one of {', '.join(LASER_MODELS)}, got {self.laser_model_type!r}")
        if self.estimate_from not in ("best_cluster", "all"):
            raise ValueError(f"estimate_from must be best_cluster or all, got {self.estimate_from!r}")
        if self.laser_range_method not in ("native", "march", "reference"):
            raise ValueError(f"laser_range_method must be native, march or reference, got {self.laser_range_method!r}")
        object.__setattr__(self, "laser_transparent_classes", tuple(self.laser_transparent_classes))
        # validate the sub-models now, with their own messages
        self.motion, self.beam, self.likelihood_field, self.recovery, self.clutter  # noqa: B018

    @classmethod
    def from_dict(cls, values):
        """From a dict of ROS parameter names (unknown names ignored), converted to each field's
        type (so ``max_particles: 2000.0`` works); raises ValueError naming a bad value."""
        kw = {}
        for f in fields(cls):
            if f.name not in values:
                continue
            v, default = values[f.name], f.default
            try:
                if isinstance(default, tuple):  # a list, or a string "glass,door" / "[glass door]"
                    if isinstance(v, str):
                        v = v.replace(",", " ").replace("[", " ").replace("]", " ").split()
                    v = tuple(str(c) for c in (v if isinstance(v, (list, tuple)) else [v]))
                elif isinstance(default, bool):  # "false" is not True
                    words = {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}
                    if str(v).strip().lower() not in words:
                        raise ValueError
                    v = words[str(v).strip().lower()]
                elif isinstance(default, int):
                    if float(v) != int(float(v)):
                        raise ValueError
                    v = int(float(v))
                elif isinstance(default, float):
                    v = float(v)
                else:
                    v = str(v)
            except (TypeError, ValueError):
                raise ValueError(f"parameter {f.name}: {values[f.name]!r} is not a valid {type(default).__name__}") from None
            kw[f.name] = v
        return cls(**kw)

    @property
    def motion(self):
        return DiffDriveParams(self.odom_alpha1, self.odom_alpha2, self.odom_alpha3, self.odom_alpha4)

    @property
    def beam(self):
        return BeamModelParams(self.laser_z_hit, self.laser_z_short, self.laser_z_max, self.laser_z_rand,
                               self.laser_sigma_hit, self.laser_lambda_short, self.laser_beam_combination)

    @property
    def likelihood_field(self):
        return LikelihoodFieldParams(self.laser_z_hit, self.laser_z_rand, self.laser_sigma_hit,
                                     self.laser_likelihood_max_dist, self.laser_beam_combination)

    @property
    def clutter(self):
        return ClutterParams(self.laser_clutter_filter, self.laser_clutter_probability, self.laser_clutter_max_share,
                             self.laser_clutter_samples)

    @property
    def recovery(self):
        return RecoveryParams(self.recovery_alpha_slow, self.recovery_alpha_fast, self.recovery_reset)

    def scan_limits(self, range_min, range_max):
        """(range_min, range_max) to use for a scan reporting these limits (amcl's overrides)."""
        lo = max(float(range_min), self.laser_min_range) if self.laser_min_range > 0 else float(range_min)
        hi = min(float(range_max), self.laser_max_range) if self.laser_max_range > 0 else float(range_max)
        return lo, hi


@dataclass(frozen=True)
class MapModels:
    smap: SensorMap
    caster: object  #: ray caster (beam model, clutter test) or None
    field: object  #: LikelihoodField (likelihood_field model) or None
    free_space: FreeSpaceSampler


@dataclass(frozen=True)
class UpdateResult:
    updated: bool  #: the filter ran (motion + sensor); False: below the update thresholds
    resampled: bool = False
    n_particles: int = 0
    injection_probability: float = 0.0  #: augmented MCL's share of random particles at this resampling
    estimate: Optional[PoseEstimate] = None
    clutter_beams: int = 0  #: beams this update left out as close, unmapped obstacles (sensors.clutter)


def _check_pose(pose, what):
    p = np.asarray(pose, dtype=np.float64).ravel()
    if p.size != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"{what} must be three finite numbers (x, y, yaw), got {pose!r}")
    return p


class Amcl:
    """The filter state and its update. Not thread-safe: the node serialises calls."""

    def __init__(self, params=None, grid=None, seed=None, cache_dir=None):
        self.params = params or AmclParams()
        self.rng = np.random.default_rng(seed)
        self.cache_dir = cache_dir
        self.recovery = AugmentedMcl(self.params.recovery)
        self.particles = None  #: (N, 3) x, y, yaw in the map frame
        self.weights = None  #: (N,) normalised
        self.estimate = None  #: PoseEstimate of the last update
        self.smap = self.caster = self.field = self.free_space = None
        self._odom_ref = None  # odometry pose at the last filter update
        self._force_update = False
        self._injected = None  # which particles the last resampling drew at random
        self._age = None  # resamplings each particle's line has survived since its injection (capped)
        self._last_scan = None  # the scan of the last measurement update (scores injection candidates)
        self._updates = 0
        self._beams = None  # beams of the current update (the budget's), for injection candidates too
        self.localizing_globally = False  #: since global_localization, until the cloud converged
        self._converged_updates = 0  # consecutive updates the global cloud has been converged
        self.last_tempering = 1.0  #: the exponent the last update weighed the scan with (pf.tempering)
        self.last_clutter_beams = 0  #: beams the last update left out as unmapped obstacles (sensors.clutter)
        if grid is not None:
            self.set_map(grid)

    # -- map ------------------------------------------------------------------------------------
    def set_map(self, grid, class_aware=True):
        """Use ``grid`` from now on (particles are kept). ``class_aware=False``: every occupied cell blocks."""
        models = self.build_map_models(grid, class_aware)
        self.use_map_models(models)
        return models.smap

    def build_map_models(self, grid, class_aware=True):
        """The map-derived models (SensorMap, caster or field, free space) without installing them:
        a node builds them outside its lock, then swaps them in with :meth:`use_map_models`."""
        transparent = self.params.laser_transparent_classes if class_aware else ()
        smap = SensorMap.from_grid(grid, transparent)
        caster = dist_field = None
        if self.params.laser_model_type == "beam" or self.params.laser_clutter_filter:  # the clutter test casts too
            caster = make_caster(smap, self.params.laser_range_method, cache_dir=self.cache_dir)
        if self.params.laser_model_type == "likelihood_field":
            dist_field = LikelihoodField(smap, self.params.laser_likelihood_max_dist)
        return MapModels(smap, caster, dist_field, FreeSpaceSampler(grid))

    def use_map_models(self, models):
        self.smap, self.caster, self.field, self.free_space = models.smap, models.caster, models.field, models.free_space

    @property
    def has_map(self):
        return self.smap is not None

    @property
    def initialized(self):
        return self.particles is not None

    # -- particle set ---------------------------------------------------------------------------
    def initialize(self, mean, cov, n=None):
        """A Gaussian cloud of ``n`` (default max_particles) particles around ``mean`` (x, y, yaw)."""
        mean = _check_pose(mean, "initial pose")
        cov = np.asarray(cov, dtype=np.float64)
        if cov.shape != (3, 3) or not np.all(np.isfinite(cov)):
            raise ValueError(f"initial covariance must be a finite 3 x 3 matrix, got shape {cov.shape}")
        cov = 0.5 * (cov + cov.T)
        if np.linalg.eigvalsh(cov).min() < -1e-12:
            raise ValueError("initial covariance must be positive semi-definite")
        n = int(n or self.params.max_particles)
        p = self.rng.multivariate_normal(mean, cov, size=n, method="eigh")
        p[:, 2] = angle_diff(p[:, 2], 0.0)
        self._set_particles(p)

    def global_localization(self, n=None):
        """Spread ``n`` (default max_particles) particles uniformly over the free space of the map."""
        if self.free_space is None:
            raise AmclError("global localization needs a map")
        self._set_particles(self.free_space.sample(int(n or self.params.max_particles), self.rng))
        p = self.params
        self.localizing_globally = p.global_ess_fraction > 0 or p.global_injection_share > 0
        self._converged_updates = 0

    def set_particles(self, poses, weights=None):
        self._set_particles(np.asarray(poses, dtype=np.float64), weights)

    def _set_particles(self, poses, weights=None):
        self.particles = np.array(poses, dtype=np.float64, copy=True)
        n = self.particles.shape[0]
        self.weights = np.full(n, 1.0 / n) if weights is None else np.asarray(weights, dtype=np.float64) / np.sum(weights)
        self._injected = np.zeros(n, dtype=bool)
        self._age = np.full(n, self.params.recovery_probation_updates)  # established, not on probation
        self._collapsed_updates = 0  # resamplings in a row whose scan ruled the established particles out
        self._odom_ref = None  # the next scan is a first one: sensor update where we are
        self.localizing_globally = False
        self.recovery.reset()
        self.estimate = estimate_pose(self.particles, self.weights, self.params.estimate_from,
                                      self.params.kld_bin_xy, self.params.kld_bin_yaw)

    def request_nomotion_update(self):
        """Run the sensor update on the next scan even if the robot has not moved."""
        self._force_update = True

    # -- the update -----------------------------------------------------------------------------
    def update(self, odom_pose, scan, max_beams=None, max_particles=None):
        """One scan with the odometry pose (x, y, yaw in the odom frame) at its time: UpdateResult.

        ``max_beams`` / ``max_particles`` lower laser_max_beams / max_particles for this update
        (a time budget, see semantic_amcl.budget); None: the parameters'."""
        beams = min(int(max_beams or self.params.laser_max_beams), self.params.laser_max_beams)
        cap = max(self.params.min_particles, min(int(max_particles or self.params.max_particles),
                                                 self.params.max_particles))
        if not self.has_map:
            raise AmclError("no map yet")
        if not self.initialized:
            raise AmclError("the filter has no particles: give an initial pose or call global localization")
        odom = _check_pose(odom_pose, "odometry pose")
        if len(scan) == 0:
            raise AmclError("the scan has no valid beam")
        if self._odom_ref is None:  # first scan: a sensor update where we are (amcl does the same)
            self._odom_ref = odom
            self._force_update = True
        ref = self._odom_ref
        moved = (math.hypot(odom[0] - ref[0], odom[1] - ref[1]) >= self.params.update_min_d
                 or abs(float(angle_diff(odom[2], ref[2]))) >= self.params.update_min_a)
        if not (moved or self._force_update):
            return UpdateResult(False, n_particles=self.particles.shape[0], estimate=self.estimate)
        self._force_update = False
        # 1. motion
        if np.any(odom != ref):
            self.particles = sample_odometry(self.particles, ref, odom, self.params.motion, self.rng)
        self._odom_ref = odom
        # 2. measurement
        self._beams = beams
        belief = ~self._injected  # the fit of the belief, not of last resampling's random guesses
        if not belief.any():
            belief[:] = True
        whole = scan.subsample(beams)
        clutter = self.clutter_beams(whole, belief)
        self.last_clutter_beams = int(clutter.sum())
        # one ray cast for both: the weights without the clutter, augmented MCL's fit with it (see _fit)
        pz, in_free_space = self._beam_values(self.particles, whole)
        log_l_whole = self._log_likelihood(pz, in_free_space)
        log_l = self._log_likelihood(pz[:, ~clutter], in_free_space) if self.last_clutter_beams else log_l_whole
        self._last_scan = whole.select(~clutter)  # injection candidates are scored without the clutter too
        self.recovery.update(self._fit(log_l_whole, belief, len(whole)))
        with np.errstate(divide="ignore"):
            log_prior = np.log(self.weights)
        beta = 1.0
        if self.localizing_globally:
            beta = tempering_exponent(log_prior, log_l, self.params.global_ess_fraction)
        self.last_tempering = beta
        with np.errstate(invalid="ignore"):
            self.weights = normalize_log_weights(log_prior + beta * log_l)
        # 3. resampling
        self._updates += 1
        resampled, p_inject = False, 0.0
        if self._updates % self.params.resample_interval == 0:
            p_inject = self._resample(cap)
            resampled = True
        # 4. estimate
        self.estimate = estimate_pose(self.particles, self.weights, self.params.estimate_from,
                                      self.params.kld_bin_xy, self.params.kld_bin_yaw)
        if self.localizing_globally:
            self._converged_updates = self._converged_updates + 1 if converged(self.estimate) else 0
            if self._converged_updates >= self.params.global_confirm_updates:
                self.localizing_globally = False
                self.recovery.reset()  # the fit of the found pose is the long-run fit from now on
        return UpdateResult(True, resampled, self.particles.shape[0], p_inject, self.estimate, self.last_clutter_beams)

    def log_likelihood(self, particles, scan, max_beams=None):
        """Log measurement likelihood (N,) of each pose for a Scan (subsampled to ``max_beams``,
        default the current update's, else laser_max_beams).

        A pose outside the map's free space (in a wall, in unknown space, off the map) has
        likelihood 0: ROS amcl gets the same from its ray casting, which reads 0 from such cells;
        without it a cloud can drift off the map, where a scan of mostly max readings fits as
        well as the truth under the cube-sum combination."""
        scan = scan.subsample(max_beams or self._beams or self.params.laser_max_beams)
        return self._log_likelihood(*self._beam_values(particles, scan))

    def _beam_values(self, particles, scan):
        """The sensor model's per-beam values (N, K) for a scan as given, and which poses are in
        the map's free space (N,)."""
        if self.params.laser_model_type == "beam":
            pz = beam_values(self.caster, particles, scan, self.params.beam)
        else:
            pz = likelihood_field_values(self.field, particles, scan, self.params.likelihood_field)
        p = np.asarray(particles)
        return pz, self.free_space.contains(p[:, 0], p[:, 1])

    def _log_likelihood(self, pz, in_free_space):
        log_l = combine_beams(pz, self.params.laser_beam_combination)
        log_l[~in_free_space] = -np.inf
        return log_l

    def _fit(self, log_l, belief, beams):
        """What augmented MCL averages (pf.recovery): the best (or mean) log likelihood of the
        belief for a scan of ``beams`` beams, per beam with the product combination.

        It is taken on the whole scan, clutter included, although the particles are weighed
        without it. Why: a wrong pose can look like a crowd. When the cloud settles on the mirror
        image of the robot's place (corridor E of the sample building, turned 180 degrees), the
        walls it does not predict are nearer than the ones it does, so the clutter filter would
        drop exactly the beams that refute it; the fit on the filtered scan then stays good and
        nothing is ever injected again (bench/amcl_kidnap.py --target e: 7 of 10 found, 9 of 10
        with the fit on every beam). A crowd does lower this fit and bring injections, but they
        are harmless: candidates are scored without the clutter, injected poses are on probation
        and take the cloud only when the tracked particles are ruled out for several updates
        (recovery_collapse_updates), which the filtered scan no longer does (bench/amcl_real.py
        --crowds 4: 0 of 20 runs lost with the beam model)."""
        log_w = float(np.max(log_l[belief])) if self.params.recovery_fit == "best" else \
            log_mean_likelihood(self.weights[belief], log_l[belief])
        if self.params.laser_beam_combination == "product":  # per beam, see pf.recovery
            log_w /= max(beams, 1)
        return log_w

    def clutter_beams(self, scan, belief):
        """Mask (K,) of the beams of ``scan`` that the belief explains as close, unmapped obstacles
        (sensors.clutter); none while localizing globally or with laser_clutter_filter off.

        The belief here is the tracked hypothesis: the established particles among ``belief``
        (those not on probation), or all of ``belief`` if none is. Hypotheses still on probation
        elsewhere would otherwise veto every beam (a beam short at the robot is rarely short 20 m
        away too): on the Intel log a third of the cloud on probation let a crowd's beams through,
        and three scans later the crowd had handed the cloud to a pose 18 m away."""
        c = self.params.clutter
        if not c.enabled or self.localizing_globally or self.caster is None:
            return np.zeros(len(scan), dtype=bool)
        tracked = belief & (self._age >= self.params.recovery_probation_updates)
        w = np.where(tracked if np.any(self.weights[tracked] > 0) else belief, self.weights, 0.0)
        poses = self.particles[belief_sample(w, c.samples)]
        ox, oy, angles = scan.beam_origins(poses)
        expected = expected_ranges(self.caster, ox[:, None], oy[:, None], angles, scan.range_max)
        return clutter_beams(scan.ranges, expected, self.params.laser_sigma_hit, c)

    def _injected_poses(self, k):
        """``k`` poses for augmented MCL: uniform over free space, or, with ``recovery_candidates``
        c > 1, drawn from k c (at most ``recovery_max_candidates``) uniform poses in proportion to
        their likelihood for the last scan (sampling-importance-resampling of the sensor's own
        distribution, as in Mixture MCL's dual samples and sensor resetting localization). A
        uniform pose lands close enough to a kidnapped robot (~0.3 m, ~10 deg) about once in 1e5
        draws in the sample building: scoring c times more candidates than are injected finds it
        c times sooner, and what is injected is plausible instead of mostly junk. The pick is only as sharp as the beam model: with
        ``product`` nearly every injected particle is on the best candidates; with ``cube_sum``,
        where a pose matching half the beams weighs half as much, it barely beats uniform."""
        n = min(k * self.params.recovery_candidates, self.params.recovery_max_candidates)
        if n <= k or self._last_scan is None:
            return self.free_space.sample(k, self.rng)
        candidates = self.free_space.sample(n, self.rng)
        log_l = self.log_likelihood(candidates, self._last_scan)
        if not np.isfinite(log_l).any():
            return candidates[:k]
        if self.params.recovery_refine > 0:
            best = np.argsort(log_l)[::-1][:self.params.recovery_refine]
            candidates[best], log_l[best] = self._refine(candidates[best], log_l[best], self._last_scan)
        return candidates[low_variance_resample(normalize_log_weights(log_l), k, self.rng)]

    #: (m, rad) steps of the local search, coarse to fine, and the tries per step
    REFINE_STEPS = ((0.4, 0.2), (0.2, 0.1), (0.1, 0.05), (0.05, 0.02))
    REFINE_TRIES = 8

    def _refine(self, poses, log_l, scan):
        """Poses moved uphill in likelihood for ``scan``: at each step of REFINE_STEPS, the best of
        REFINE_TRIES Gaussian perturbations of each pose replaces it if it fits better.

        Why: with a sharp beam model a uniform pose fits only within a few cm and degrees of the
        robot, so in a large building (the 1 000 m2 sample) it almost never lands there: in corridor
        E a kidnapped robot's own pose scored e^-3 per scan while no candidate in 30 s came within
        0.5 m of it and the cloud kept a mirrored pose at e^-10 to e^-30. Climbing from the best
        candidates widens that target to about a metre and 20 degrees. What is injected is still
        only a proposal: it must then win, and it is on probation (confirmation_weights)."""
        poses, log_l = poses.copy(), log_l.copy()
        m = len(poses)
        for step_xy, step_yaw in self.REFINE_STEPS:
            trial = np.repeat(poses, self.REFINE_TRIES, axis=0)
            trial[:, :2] += self.rng.normal(0.0, step_xy, (len(trial), 2))
            trial[:, 2] = angle_diff(trial[:, 2] + self.rng.normal(0.0, step_yaw, len(trial)), 0.0)
            trial_l = self.log_likelihood(trial, scan).reshape(m, self.REFINE_TRIES)
            pick = np.argmax(trial_l, axis=1)
            best_l = trial_l[np.arange(m), pick]
            better = best_l > log_l
            poses[better] = trial.reshape(m, self.REFINE_TRIES, 3)[np.arange(m), pick][better]
            log_l[better] = best_l[better]
        return poses, log_l

    def _resample(self, cap=None):
        p = self.params
        m = cap or p.max_particles
        weights = self.weights
        if p.recovery_probation_updates > 0 and not self.localizing_globally:
            young = self._age < p.recovery_probation_updates
            collapsed = established_collapsed(weights, young, p.recovery_collapse_share)
            self._collapsed_updates = self._collapsed_updates + 1 if collapsed else 0
            weights = confirmation_weights(weights, young, p.recovery_probation_share,
                                           collapsed and self._collapsed_updates >= p.recovery_collapse_updates)
        idx = low_variance_resample(weights, m, self.rng)
        idx = idx[self.rng.permutation(m)]  # the KLD cut keeps a prefix: a random subset
        new = self.particles[idx]
        age = np.minimum(self._age[idx] + 1, max(p.recovery_probation_updates, 1))
        p_inject = self.recovery.injection_probability
        if self.localizing_globally:
            p_inject = max(p_inject, p.global_injection_share)
        swap = np.zeros(m, dtype=bool)
        if p_inject > 0 and len(self.free_space):
            swap = self.rng.random(m) < p_inject
            k = int(swap.sum())
            if k:
                new[swap] = self._injected_poses(k)
                age[swap] = 0
                if not self.localizing_globally:
                    self.recovery.after_injection()
        n = kld_prefix_length(bin_keys(new, p.kld_bin_xy, p.kld_bin_yaw), p.kld_err, p.kld_z,
                              min(p.min_particles, m), m)
        self.particles = new[:n].copy()
        self._age = age[:n].copy()
        self._injected = swap[:n].copy()
        self.weights = np.full(n, 1.0 / n)
        return p_inject
