"""Locate one UWB beacon (anchor) from ranges measured at known robot tag positions.

This is trilateration the other way round: the robot's tag positions are known (from the
robot's localisation) and the beacon's horizontal position is unknown; its height is known.
The method is the paper's ("UWB-based equipment localization"):

1. *Height removal.* The tag rides at ``z_i`` and the beacon at ``anchor_z``, so the horizontal
   range is ``h_i = sqrt(max(r_i^2 - (anchor_z - z_i)^2, 0))`` and the problem becomes 2-D.
2. *Linear least squares.* Subtracting the circle equation of the last position ``n`` from
   that of position ``i`` cancels the quadratic term and leaves one linear row per position::

       2 (x_n - x_i) x + 2 (y_n - y_i) y = h_i^2 - h_n^2 - x_i^2 - y_i^2 + x_n^2 + y_n^2

   solved as ``x = (A^T A)^-1 A^T b`` (computed with ``lstsq``, which is the same minimiser
   without forming the normal equations).
3. *Trust Region Reflective refinement* (``scipy.optimize.least_squares(method="trf")``) of
   the 3-D range residuals ``r_i - ||(x, y, anchor_z) - tag_i||`` from the linear estimate.
   A robust loss (``soft_l1``, ``huber``, ``cauchy``) with scale ``f_scale`` down-weights
   non-line-of-sight ranges, which are too long by tens of centimetres.

The covariance of the estimate is the Gauss-Newton one, ``sigma^2 (J^T W J)^-1``, with ``J`` the
Jacobian of the predicted ranges, ``W`` the robust loss's weights (identity for the plain
loss) and ``sigma^2`` the weighted residual variance with ``n - 2`` degrees of freedom.

Run this file to locate one simulated beacon.
"""
from dataclasses import dataclass
import math

import numpy as np

#: Losses accepted by :func:`locate_beacon` ("linear" is plain least squares, as in the paper).
LOSSES = ("linear", "soft_l1", "huber", "cauchy")


@dataclass(frozen=True)
class GeometryLimits:
    """When a set of robot positions is able to locate a beacon.

    Positions on (or near) one line cannot tell a beacon from its mirror image across that
    line, and the linear system becomes ill-conditioned: the paper makes the robot drive a
    winding path for this reason. The spread is measured along the principal axes of the
    positions (square roots of the eigenvalues of their 2x2 covariance).
    """

    #: Fewest positions: 2 unknowns, one row is used up as the reference position ``n``, and
    #: at least 2 degrees of freedom are left to estimate the residual variance.
    min_positions: int = 4
    #: Smallest standard deviation of the positions across their principal axis (m). Below
    #: the Pozyx ranging noise (~0.10 m) the mirror ambiguity is not resolved.
    min_spread: float = 0.10
    #: Largest ratio of the spread along the principal axis to the spread across it; bounds
    #: the condition number of the linear system ``A``.
    max_aspect: float = 50.0
    #: Largest condition number of the fit's information matrix ``J^T W J`` (the ratio of its
    #: eigenvalues; the square of the ratio of the error ellipse's axes). Positions spread in two
    #: dimensions can still all lie nearly in line *with the beacon* (a corridor driven through
    #: the tag): every range then measures the same direction and the other is a guess. Measured
    #: with 0.1 m ranging noise: a winding survey around the beacon gives 1-2, the paper's
    #: anchors beside its path up to 30, a corridor driven through the tag (0.3 m wobble) 110-165.
    max_condition: float = 100.0
    #: A fit is refused as ambiguous when the refinement started from the estimate's mirror image
    #: across the positions' principal line ends more than ``mirror_separation`` m away and fits
    #: the ranges nearly as well (robust cost below ``mirror_cost_ratio`` times the best): a
    #: corridor driven past a tag cannot tell which side of it the tag is. Measured in the demo's
    #: drive back: the wrong side fitted with residual rms 0.104 m, sd 0.05 m ("good"), 4.5 m off.
    mirror_cost_ratio: float = 1.5
    mirror_separation: float = 0.5


@dataclass(frozen=True)
class BeaconFit:
    """A located beacon: estimate, uncertainty and how well the ranges agree with it."""

    xy: np.ndarray  #: (2,) estimated beacon position in the map frame, m
    covariance: np.ndarray  #: (2, 2) covariance of ``xy``, m^2
    rms: float  #: root mean square of the 3-D range residuals at ``xy``, m
    n: int  #: number of ranges used
    condition: float  #: condition number of the information matrix (see GeometryLimits.max_condition)
    loss: str  #: loss function of the refinement
    linear_xy: np.ndarray  #: (2,) the linear least-squares estimate the refinement started from

    @property
    def std_xy(self):
        """(2,) standard deviations of x and y, m."""
        return np.sqrt(np.maximum(np.diag(self.covariance), 0.0))

    @property
    def covariance_xy(self):
        """The covariance as 4 floats, 2x2 row-major (the layout of birs_msgs/Equipment)."""
        return tuple(float(v) for v in self.covariance.ravel())


# -- input checks ---------------------------------------------------------------------------------
def _as_tag_positions(positions, tag_z):
    """(N, 3) array of tag positions from (N, 2) + tag_z or (N, 3)."""
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"positions must be an (N, 2) array with tag_z or an (N, 3) array, got shape {p.shape}")
    if p.shape[1] == 2:
        if tag_z is None:
            raise ValueError("positions are (N, 2): give the tag height tag_z (m), or pass (N, 3) positions")
        if not math.isfinite(float(tag_z)):
            raise ValueError(f"tag_z must be a finite number, got {tag_z!r}")
        p = np.column_stack([p, np.full(len(p), float(tag_z))])
    if not np.isfinite(p).all():
        bad = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
        raise ValueError(f"positions must be finite numbers: position {bad} is {p[bad].tolist()}")
    return p


def _checked_inputs(positions, ranges, anchor_z, tag_z, limits):
    tags = _as_tag_positions(positions, tag_z)
    r = np.asarray(ranges, dtype=float)
    if r.ndim != 1:
        raise ValueError(f"ranges must be a 1-D sequence, got shape {r.shape}")
    if len(r) != len(tags):
        raise ValueError(f"positions and ranges differ in length: {len(tags)} positions, {len(r)} ranges")
    if len(r) < limits.min_positions:
        raise ValueError(f"need at least {limits.min_positions} positions to locate a beacon, got {len(r)}")
    if not np.isfinite(r).all():
        bad = int(np.flatnonzero(~np.isfinite(r))[0])
        raise ValueError(f"ranges must be finite numbers: range {bad} is {r[bad]}")
    if (r < 0).any():
        bad = int(np.flatnonzero(r < 0)[0])
        raise ValueError(f"ranges must be non-negative: range {bad} is {r[bad]}")
    try:
        anchor_z = float(anchor_z)
    except (TypeError, ValueError):
        raise ValueError(f"anchor_z must be a number (m), got {anchor_z!r}") from None
    if not math.isfinite(anchor_z):
        raise ValueError(f"anchor_z must be a finite number (m), got {anchor_z}")
    check_geometry(tags[:, :2], limits)
    return tags, r, anchor_z


def principal_spreads(xy):
    """(along, across): standard deviations of 2-D points along and across their principal axis."""
    xy = np.asarray(xy, dtype=float)
    if len(xy) < 2:
        return 0.0, 0.0
    eig = np.linalg.eigvalsh(np.cov(xy[:, :2].T, bias=True))
    return float(math.sqrt(max(eig[1], 0.0))), float(math.sqrt(max(eig[0], 0.0)))


def geometry_problem(xy, limits=GeometryLimits()):
    """Why these 2-D positions cannot locate a beacon (one sentence), or None when they can."""
    xy = np.asarray(xy, dtype=float)
    if len(xy) < limits.min_positions:
        return f"need at least {limits.min_positions} positions to locate a beacon, got {len(xy)}"
    along, across = principal_spreads(xy)
    if across < limits.min_spread:
        return (f"positions are (nearly) colinear: spread across their principal axis is {across:.3f} m "
                f"(need >= {limits.min_spread:.2f} m); drive a winding path")
    if along > limits.max_aspect * across:
        return (f"positions are (nearly) colinear: spread along/across their principal axis is "
                f"{along:.2f} m / {across:.3f} m (ratio > {limits.max_aspect:g}); drive a winding path")
    return None


def check_geometry(xy, limits=GeometryLimits()):
    """Raise ValueError (saying why) unless the 2-D positions can locate a beacon."""
    problem = geometry_problem(xy, limits)
    if problem:
        raise ValueError(problem)


# -- the two steps ----------------------------------------------------------------------------------
def horizontal_ranges(tags, ranges, anchor_z):
    """Project 3-D ranges onto the floor plane; a range shorter than the height gap gives 0."""
    dz = anchor_z - tags[:, 2]
    return np.sqrt(np.maximum(ranges ** 2 - dz ** 2, 0.0))


def _linear_solution(tags, ranges, anchor_z):
    h = horizontal_ranges(tags, ranges, anchor_z)
    x, y = tags[:, 0], tags[:, 1]
    A = 2.0 * np.column_stack([x[-1] - x[:-1], y[-1] - y[:-1]])
    b = h[:-1] ** 2 - h[-1] ** 2 - x[:-1] ** 2 - y[:-1] ** 2 + x[-1] ** 2 + y[-1] ** 2
    solution, *_ = np.linalg.lstsq(A, b, rcond=None)
    return solution


def linear_estimate(positions, ranges, anchor_z, *, tag_z=None, limits=GeometryLimits()):
    """The paper's linear least-squares estimate alone, (2,) array. Checks inputs like
    :func:`locate_beacon`."""
    tags, r, anchor_z = _checked_inputs(positions, ranges, anchor_z, tag_z, limits)
    return _linear_solution(tags, r, anchor_z)


def _loss_weights(residuals, loss, f_scale):
    """rho'(z) of scipy's losses at z = (residual / f_scale)^2: each range's weight at the optimum."""
    z = (residuals / f_scale) ** 2
    if loss == "soft_l1":
        return 1.0 / np.sqrt(1.0 + z)
    if loss == "huber":
        return np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1.0)))
    if loss == "cauchy":
        return 1.0 / (1.0 + z)
    return np.ones_like(z)


def _mirror(xy, positions):
    """``xy`` reflected across the principal line of ``positions`` (through their centroid)."""
    centre = positions.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov(positions.T, bias=True))
    axis = vectors[:, 1]  # the direction of the largest spread
    d = np.asarray(xy, dtype=float) - centre
    return centre + 2.0 * (d @ axis) * axis - d


def locate_beacon_with_covariance(positions, ranges, anchor_z, loss="linear", *, tag_z=None, f_scale=0.3,
                                  limits=GeometryLimits()):
    """Locate a beacon at known height ``anchor_z`` from ``ranges`` measured at tag ``positions``.

    ``positions`` is (N, 3) tag positions, or (N, 2) with the tag height ``tag_z``; ``ranges``
    (N,) are 3-D tag-to-beacon ranges (m). ``loss`` is one of :data:`LOSSES`; ``f_scale`` (m)
    is the residual beyond which the robust losses treat a range as an outlier (about 3 times
    the ranging noise). Returns a :class:`BeaconFit`. Raises ValueError, saying what is wrong,
    for mismatched lengths, fewer than ``limits.min_positions`` positions, non-finite or
    negative ranges, (nearly) colinear positions, positions nearly in line with the beacon
    (``limits.max_condition``), or ranges that fit the estimate's mirror image across the path
    about as well (``limits.mirror_cost_ratio``).
    """
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {', '.join(LOSSES)}; got {loss!r}")
    if not (f_scale > 0 and math.isfinite(f_scale)):
        raise ValueError(f"f_scale must be a positive number of metres, got {f_scale!r}")
    from scipy.optimize import least_squares  # here, not at the top: the locator starts without it
    tags, r, anchor_z = _checked_inputs(positions, ranges, anchor_z, tag_z, limits)
    start = _linear_solution(tags, r, anchor_z)
    dz2 = (anchor_z - tags[:, 2]) ** 2

    def predicted(p):
        return np.sqrt((p[0] - tags[:, 0]) ** 2 + (p[1] - tags[:, 1]) ** 2 + dz2)

    def residuals(p):
        return predicted(p) - r

    def jacobian(p):
        d = np.maximum(predicted(p), 1e-9)
        return np.column_stack([(p[0] - tags[:, 0]) / d, (p[1] - tags[:, 1]) / d])

    result = least_squares(residuals, start, jac=jacobian, method="trf", loss=loss, f_scale=f_scale)
    # the other side of the path: take it if it fits better, refuse the fit if about as well
    mirrored = least_squares(residuals, _mirror(result.x, tags[:, :2]), jac=jacobian, method="trf", loss=loss,
                             f_scale=f_scale)
    best, other = (mirrored, result) if mirrored.cost < result.cost else (result, mirrored)
    if (np.linalg.norm(other.x - best.x) > limits.mirror_separation
            and other.cost < limits.mirror_cost_ratio * best.cost):
        raise ValueError(f"ambiguous geometry: the ranges fit ({best.x[0]:.2f}, {best.x[1]:.2f}) and its mirror image "
                         f"({other.x[0]:.2f}, {other.x[1]:.2f}) across the path about equally well (cost ratio "
                         f"{other.cost / max(best.cost, 1e-12):.2f} < {limits.mirror_cost_ratio:g}); drive around it")
    result = best
    xy = result.x
    res = residuals(xy)
    weights = _loss_weights(res, loss, f_scale)
    J = jacobian(xy)
    # Weighted residual variance, corrected for the 2 estimated unknowns.
    n = len(r)
    sigma2 = float(np.sum(weights * res ** 2) / np.sum(weights) * n / (n - 2))
    information = J.T @ (weights[:, None] * J)
    eig = np.linalg.eigvalsh(information)
    condition = float(eig[1] / eig[0]) if eig[0] > 0 else math.inf
    if not condition <= limits.max_condition:
        raise ValueError(f"degenerate geometry: the positions see the beacon from too few directions (condition "
                         f"number {condition:.0f} > {limits.max_condition:g}; they lie nearly in line with it, the "
                         f"estimate near ({xy[0]:.2f}, {xy[1]:.2f})); drive around it")
    covariance = sigma2 * np.linalg.pinv(information)
    return BeaconFit(xy=np.asarray(xy, dtype=float), covariance=covariance,
                     rms=float(np.sqrt(np.mean(res ** 2))), n=n, condition=condition, loss=loss, linear_xy=start)


def locate_beacon(positions, ranges, anchor_z, loss="linear", *, tag_z=None, f_scale=0.3,
                  limits=GeometryLimits()):
    """The beacon's (2,) map position; see :func:`locate_beacon_with_covariance`."""
    return locate_beacon_with_covariance(positions, ranges, anchor_z, loss, tag_z=tag_z, f_scale=f_scale,
                                         limits=limits).xy


def main():
    rng = np.random.default_rng(1)
    beacon = np.array([3.5, -2.7, 1.86])
    t = np.linspace(0.0, 1.0, 70)
    path = np.column_stack([0.5 + 4.5 * t, 1.2 * np.sin(2 * np.pi * 1.5 * t), np.full(70, 0.78)])
    ranges = np.linalg.norm(path - beacon, axis=1) + rng.normal(0.0, 0.10, 70)
    for loss in ("linear", "soft_l1"):
        fit = locate_beacon_with_covariance(path, ranges, beacon[2], loss)
        err = np.linalg.norm(fit.xy - beacon[:2])
        print(f"{loss:8s} beacon at ({fit.xy[0]:.3f}, {fit.xy[1]:.3f}) +- ({fit.std_xy[0]:.3f}, "
              f"{fit.std_xy[1]:.3f}) m, error {err:.3f} m, residual rms {fit.rms:.3f} m, linear start "
              f"({fit.linear_xy[0]:.3f}, {fit.linear_xy[1]:.3f})")


if __name__ == "__main__":
    main()
