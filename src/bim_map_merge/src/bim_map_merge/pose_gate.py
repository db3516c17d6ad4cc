"""Which scans may be merged: only those taken while the localization is sure and current.

A scan merged from a wrong pose draws the walls it sees in the wrong place: a blown-up AMCL
cloud (a recovery, a kidnapping) or an AMCL running a second behind on a starved computer turns
one pallet into two strips. The merger reads AMCL's birs_msgs/LocalizationStatus and skips scans
while the position or heading standard deviation, or AMCL's lag, is above its limit.
"""
from dataclasses import dataclass
import math


@dataclass(frozen=True)
class PoseGateParams:
    #: m; above this position standard deviation scans are not merged. AMCL tracking the sample
    #: building reports 0.03 m typically and at most 0.09 m on a saturated machine.
    max_pose_std: float = 0.15
    #: rad; idem for the heading (typically 0.001-0.01 rad): 0.05 rad moves a wall 8 m away by 0.4 m.
    max_yaw_std: float = 0.05
    #: s from a scan's stamp to the end of AMCL's update of it beyond which AMCL is behind.
    max_localization_lag: float = 1.0

    def __post_init__(self):
        for name in ("max_pose_std", "max_yaw_std", "max_localization_lag"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"PoseGateParams.{name} must be a finite number > 0, got {v!r}")


def why_not_merge(params, position_std, yaw_std, lag):
    """Why a scan must not be merged with this localization (one phrase), or None when it may."""
    if position_std > params.max_pose_std:
        return f"the localization is uncertain (position sd {position_std:.2f} m > {params.max_pose_std:g} m)"
    if yaw_std > params.max_yaw_std:
        return f"the localization is uncertain (heading sd {yaw_std:.3f} rad > {params.max_yaw_std:g} rad)"
    if lag > params.max_localization_lag:
        return f"the localization runs {lag:.1f} s behind (max_localization_lag {params.max_localization_lag:g} s)"
    return None
