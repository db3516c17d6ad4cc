"""How good a located equipment position is, and whether a new estimate may replace a stored one.

The database keeps one position per item. A new fit replaces it only when it is better, so a
poor fit (ranges collected on a straight drive past the tag, say) never overwrites a good
survey:

* the uncertainty of an estimate is its largest standard deviation, the square root of the
  largest eigenvalue of its 2x2 covariance (the semi-major axis of the 1-sigma ellipse);
* a new estimate replaces the stored one when its uncertainty is smaller, or when the stored one
  has none (a position from the model), or when the new one has none (typed in by hand: a
  person's word overrides any fit). A confident fit far from the stored one is *not* taken as
  "the item moved": on the demo's drive back a fit of the mirror image across the corridor had
  sd 0.05 m 4.5 m from the truth. Equipment that was moved is corrected by hand, or by a fit
  better than the stored one (a survey of its room).

Quality, for people reading the database: ``good`` up to 0.10 m uncertainty (the UWB ranging
noise), ``fair`` up to 0.30 m (the room of the item is still right), ``poor`` beyond.
"""
import math

import numpy as np

#: what every figure of an item's position error is, wherever BIRS writes one (service answers,
#: logs, the operator page, the BCF topic, the as-found IFC's ErrorEstimate)
UNCERTAINTY_NAME = "largest standard deviation, 1 sigma"
GOOD_SD_M = 0.10
FAIR_SD_M = 0.30
QUALITIES = ("good", "fair", "poor")


def _matrix(covariance_xy):
    c = np.asarray(covariance_xy, dtype=float).reshape(2, 2)
    return (c + c.T) / 2.0


def has_covariance(covariance_xy):
    """False for the all-zero covariance of a position that was not measured."""
    return bool(np.any(np.asarray(covariance_xy, dtype=float) != 0.0))


def uncertainty_m(covariance_xy):
    """Largest standard deviation (m) of a 2x2 row-major covariance; inf when it is not a valid one."""
    c = _matrix(covariance_xy)
    if not np.isfinite(c).all():
        return math.inf
    eig = np.linalg.eigvalsh(c)
    if eig[0] < -1e-12:  # not positive semi-definite: not an uncertainty at all
        return math.inf
    return float(math.sqrt(max(eig[1], 0.0)))


def quality(covariance_xy):
    """'good', 'fair' or 'poor' (see the module docstring); '' for an unmeasured position."""
    if not has_covariance(covariance_xy):
        return ""
    sd = uncertainty_m(covariance_xy)
    return "good" if sd <= GOOD_SD_M else "fair" if sd <= FAIR_SD_M else "poor"


def describe(item):
    """'(x, y), sd 0.04 m, good, 70 ranges' for logs and service messages."""
    text = f"({item.position[0]:.3f}, {item.position[1]:.3f})"
    if has_covariance(item.covariance_xy):
        text += f", sd {uncertainty_m(item.covariance_xy):.3f} m, {quality(item.covariance_xy)}"
    return text + (f", {item.n_ranges} ranges" if item.n_ranges else "")


def replaces(new, stored):
    """(True/False, why): whether estimate ``new`` should replace ``stored`` (bim.Equipment; stored
    may be None)."""
    if stored is None:
        return True, "first estimate"
    if not has_covariance(new.covariance_xy):
        return True, "a position given by hand (no uncertainty) always replaces"
    if not has_covariance(stored.covariance_xy):
        return True, "the stored position was not measured"
    new_sd, old_sd = uncertainty_m(new.covariance_xy), uncertainty_m(stored.covariance_xy)
    if not math.isfinite(new_sd):
        return False, "the new covariance is not a valid one"
    if new_sd < old_sd:
        return True, f"better: sd {new_sd:.3f} m < stored {old_sd:.3f} m"
    return False, f"not better: sd {new_sd:.3f} m >= stored {old_sd:.3f} m"
