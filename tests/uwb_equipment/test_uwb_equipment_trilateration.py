"""Beacon trilateration: accuracy, uncertainty, robustness and input checks."""
import numpy as np
import pytest

from uwb_equipment.trilateration import (GeometryLimits, geometry_problem, horizontal_ranges, linear_estimate,
                                         locate_beacon, locate_beacon_with_covariance)

BEACON = np.array([3.52, -2.72, 1.86])
TAG_Z = 0.78


def winding(n=70, offset=(0.0, 0.0)):
    t = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.5 + 4.5 * t + offset[0], 1.2 * np.sin(3.0 * np.pi * t) + offset[1]])


def exact_ranges(xy, beacon=BEACON, tag_z=TAG_Z):
    return np.linalg.norm(np.column_stack([xy, np.full(len(xy), tag_z)]) - beacon, axis=1)


@pytest.mark.parametrize("loss", ["linear", "soft_l1", "huber", "cauchy"])
def test_exact_ranges_give_the_beacon_to_a_millimetre(loss):
    xy = winding()
    located = locate_beacon(xy, exact_ranges(xy), BEACON[2], loss, tag_z=TAG_Z)
    assert np.linalg.norm(located - BEACON[:2]) < 1e-3


def test_linear_step_alone_is_exact_on_exact_ranges_and_3d_positions_equal_2d_plus_height():
    xy = winding(20)
    tags = np.column_stack([xy, np.full(20, TAG_Z)])
    assert np.linalg.norm(linear_estimate(tags, exact_ranges(xy), BEACON[2]) - BEACON[:2]) < 1e-6
    np.testing.assert_allclose(locate_beacon(tags, exact_ranges(xy), BEACON[2]),
                               locate_beacon(xy, exact_ranges(xy), BEACON[2], tag_z=TAG_Z), atol=1e-9)


def test_tag_heights_may_vary_per_position():
    xy = winding(30)
    tags = np.column_stack([xy, np.linspace(0.5, 1.0, 30)])
    ranges = np.linalg.norm(tags - BEACON, axis=1)
    assert np.linalg.norm(locate_beacon(tags, ranges, BEACON[2]) - BEACON[:2]) < 1e-3


def test_the_anchor_height_matters_to_the_refinement_not_to_the_linear_step():
    xy = winding()
    ranges = exact_ranges(xy)
    # A constant height gap adds the same dz^2 to every squared range: the row differences of
    # the linear system cancel it ...
    for wrong_z in (TAG_Z, 2.5):
        assert np.linalg.norm(linear_estimate(xy, ranges, wrong_z, tag_z=TAG_Z) - BEACON[:2]) < 1e-6
    # ... but the TRF refinement fits 3-D ranges, so a wrong height moves it by decimetres.
    assert np.linalg.norm(locate_beacon(xy, ranges, TAG_Z, tag_z=TAG_Z) - BEACON[:2]) > 0.1
    tags = np.array([[0.0, 0.0, 0.78]])
    assert horizontal_ranges(tags, np.array([0.5]), 1.86)[0] == 0.0  # shorter than the height gap


def noisy_errors(loss, runs=50, sigma=0.10, nlos_fraction=0.0, seed=7):
    errors, predicted = [], []
    for k in range(runs):
        rng = np.random.default_rng([seed, k])
        xy = winding(offset=rng.uniform(-0.2, 0.2, 2))
        ranges = exact_ranges(xy) + rng.normal(0.0, sigma, len(xy))
        nlos = rng.random(len(xy)) < nlos_fraction
        ranges[nlos] += rng.exponential(0.5, nlos.sum())
        fit = locate_beacon_with_covariance(xy, ranges, BEACON[2], loss, tag_z=TAG_Z)
        errors.append(fit.xy - BEACON[:2])
        predicted.append(fit.std_xy)
    return np.asarray(errors), np.asarray(predicted)


def test_noisy_ranges_give_errors_of_the_expected_size_and_honest_covariance():
    errors, predicted = noisy_errors("linear")
    distance = np.hypot(errors[:, 0], errors[:, 1])
    # 70 ranges of 10 cm noise: a few centimetres, neither exact nor decimetres.
    assert 0.005 < distance.mean() < 0.06
    assert distance.max() < 0.15
    # The covariance's standard deviations match the scatter of the estimates (within 40 %).
    ratio = predicted.mean(axis=0) / errors.std(axis=0)
    assert np.all((ratio > 0.6) & (ratio < 1.4)), ratio


def test_robust_loss_beats_plain_least_squares_with_10_percent_nlos_outliers():
    plain, _ = noisy_errors("linear", nlos_fraction=0.10)
    robust, _ = noisy_errors("soft_l1", nlos_fraction=0.10)
    plain_mean = np.hypot(plain[:, 0], plain[:, 1]).mean()
    robust_mean = np.hypot(robust[:, 0], robust[:, 1]).mean()
    assert robust_mean < 0.8 * plain_mean, (robust_mean, plain_mean)


def test_the_fit_reports_n_rms_and_the_linear_start():
    xy = winding()
    ranges = exact_ranges(xy) + np.random.default_rng(0).normal(0.0, 0.1, len(xy))
    fit = locate_beacon_with_covariance(xy, ranges, BEACON[2], tag_z=TAG_Z)
    assert fit.n == 70 and fit.loss == "linear"
    assert 0.05 < fit.rms < 0.15
    assert np.allclose(fit.linear_xy, linear_estimate(xy, ranges, BEACON[2], tag_z=TAG_Z))
    cov = np.asarray(fit.covariance_xy).reshape(2, 2)
    assert np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0)


XY = winding(10)
RANGES = exact_ranges(XY)


@pytest.mark.parametrize("positions, ranges, kwargs, message", [
    (XY[:3], RANGES[:3], {}, "need at least 4 positions to locate a beacon, got 3"),
    (XY, RANGES[:9], {}, "positions and ranges differ in length: 10 positions, 9 ranges"),
    (XY, np.where(np.arange(10) == 4, np.nan, RANGES), {}, "ranges must be finite numbers: range 4 is nan"),
    (XY, np.where(np.arange(10) == 2, -0.5, RANGES), {}, "ranges must be non-negative: range 2 is -0.5"),
    (np.column_stack([np.linspace(0, 5, 10), np.zeros(10)]), RANGES, {}, "positions are (nearly) colinear"),
    (np.column_stack([np.linspace(0, 5, 10), 1e-3 * np.sin(np.arange(10))]), RANGES, {},
     "spread across their principal axis is 0.001 m"),
    (XY, RANGES, {"tag_z": None}, "positions are (N, 2): give the tag height tag_z"),
    (np.zeros((10, 4)), RANGES, {}, "positions must be an (N, 2) array with tag_z or an (N, 3) array"),
    (np.where(np.arange(10)[:, None] == 3, np.inf, XY), RANGES, {}, "positions must be finite numbers: position 3"),
    (XY, RANGES, {"anchor_z": float("nan")}, "anchor_z must be a finite number"),
    (XY, RANGES, {"loss": "l1"}, "loss must be one of linear, soft_l1, huber, cauchy; got 'l1'"),
    (XY, RANGES, {"f_scale": 0.0}, "f_scale must be a positive number"),
])
def test_bad_input_raises_a_clear_value_error(positions, ranges, kwargs, message):
    kwargs = {"anchor_z": BEACON[2], "tag_z": TAG_Z, **kwargs}
    with pytest.raises(ValueError) as info:
        locate_beacon(positions, ranges, kwargs.pop("anchor_z"), **kwargs)
    assert message in str(info.value)


def test_nearly_colinear_is_judged_relative_to_the_path_length():
    long_thin = np.column_stack([np.linspace(0, 20, 70), 0.15 * np.sin(np.linspace(0, 9, 70))])
    assert "ratio > 50" in geometry_problem(long_thin)
    assert geometry_problem(long_thin, GeometryLimits(max_aspect=1000.0)) is None
    assert geometry_problem(winding()) is None
