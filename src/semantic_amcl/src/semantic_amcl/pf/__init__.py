"""Generic particle-filter parts: resampling, KLD-sampling, augmented MCL, tempering, free-space sampling, estimates."""
from .estimate import PoseEstimate, cluster_labels, estimate_pose, weighted_mean_cov
from .free_space import FreeSpaceError, FreeSpaceSampler
from .kld import bin_keys, kld_prefix_length, kld_sample_count, occupied_bins
from .recovery import AugmentedMcl, RecoveryParams, confirmation_weights, established_collapsed, log_mean_likelihood
from .resampling import low_variance_resample, normalize_log_weights
from .tempering import converged, effective_sample_size, tempering_exponent

__all__ = ["PoseEstimate", "cluster_labels", "estimate_pose", "weighted_mean_cov", "FreeSpaceError",
           "FreeSpaceSampler", "bin_keys", "kld_prefix_length", "kld_sample_count", "occupied_bins",
           "AugmentedMcl", "RecoveryParams", "confirmation_weights", "established_collapsed", "log_mean_likelihood", "low_variance_resample",
           "normalize_log_weights", "converged", "effective_sample_size", "tempering_exponent"]
