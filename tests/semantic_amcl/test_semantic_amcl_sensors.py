"""Laser models: beam mixture, cube-sum / product combination, class-aware likelihood field, scans."""
import math

import numpy as np
import pytest

from semantic_amcl.map import MarchCaster, SensorMap
from semantic_amcl.sensors import (BeamModelParams, LikelihoodField, LikelihoodFieldParams, Scan, ScanError,
                                   beam_log_weights, beam_probabilities, combine_beams, likelihood_field_log_weights)
from semantic_amcl_helpers import simulate_scan, synthetic_building

P = BeamModelParams()


def test_beam_mixture_terms():
    rmax = 10.0
    expected = np.array([[5.0, 5.0, 5.0, 5.0, 10.0, 5.0]])
    measured = np.array([5.0, 5.4, 4.6, 2.0, 10.0, 10.0])
    pz = beam_probabilities(measured, expected, rmax, P)[0]
    hit_peak = P.z_hit + P.z_rand / rmax
    assert pz[0] == pytest.approx(hit_peak)  # on the expected range
    assert pz[1] == pytest.approx(P.z_hit * math.exp(-0.4 ** 2 / (2 * 0.2 ** 2)) + P.z_rand / rmax)
    # short readings (an unexpected obstacle in front) also get the exponential term
    short = P.z_short * P.lambda_short * math.exp(-P.lambda_short * 4.6)
    assert pz[2] == pytest.approx(pz[1] + short, rel=1e-3)
    assert pz[3] == pytest.approx(P.z_short * P.lambda_short * math.exp(-0.2) + P.z_rand / rmax + P.z_hit * math.exp(-9 / 0.08))
    assert pz[4] == pytest.approx(P.z_hit + P.z_max)  # max reading where the map expects nothing
    assert pz[5] == pytest.approx(P.z_max + P.z_hit * math.exp(-25 / 0.08))  # max reading where a wall is expected
    assert np.all(np.diff(beam_probabilities(np.array([5.0]), np.array([[5.0], [5.2], [5.5], [6.5]]), rmax, P)[:, 0]) < 0)


def test_combinations():
    pz = np.array([[0.9, 0.9, 0.9], [0.9, 0.9, 0.01]])
    cube = combine_beams(pz, "cube_sum")
    prod = combine_beams(pz, "product")
    assert cube[0] == pytest.approx(math.log(1 + 3 * 0.729))
    assert prod[0] == pytest.approx(3 * math.log(0.9))
    # one bad beam costs the product a factor 90, the cube sum only a third
    assert prod[0] - prod[1] == pytest.approx(math.log(90))
    assert cube[0] - cube[1] < math.log(1.6)
    with pytest.raises(ValueError, match="laser_beam_combination"):
        BeamModelParams(combination="sum")
    with pytest.raises(ValueError, match="laser_sigma_hit"):
        BeamModelParams(sigma_hit=0.0)


def test_scan_conventions():
    ranges = [1.0, float("inf"), float("nan"), float("-inf"), 0.01, 35.0, 2.0]
    angles = np.linspace(-1, 1, len(ranges))
    s = Scan.from_ranges(ranges, angles, 0.05, 30.0, laser_pose=(0.12, 0.0, 0.5))
    assert s.ranges.tolist() == [1.0, 30.0, 30.0, 2.0]  # inf and beyond range_max: max readings
    assert s.is_max.tolist() == [False, True, True, False]
    assert s.angles == pytest.approx(angles[[0, 1, 5, 6]] + 0.5)  # NaN, -inf, < range_min dropped
    assert s.origin == (0.12, 0.0)
    with pytest.raises(ScanError, match="empty"):
        Scan.from_ranges([], [], 0.0, 10.0)
    with pytest.raises(ScanError, match="range_max"):
        Scan.from_ranges([1.0], [0.0], 0.0, float("nan"))
    many = Scan.from_ranges(np.arange(1, 721, dtype=float) / 100, np.linspace(-math.pi, math.pi, 720), 0.0, 30.0)
    sub = many.subsample(60)
    assert len(sub) == 60 and sub.angles[0] == many.angles[0] and sub.angles[-1] == many.angles[-1]
    assert np.allclose(np.diff(sub.angles), np.diff(sub.angles)[0], atol=0.01)
    # laser origin in the world for particles facing east and north
    ox, oy, a = s.beam_origins(np.array([[1.0, 2.0, 0.0], [1.0, 2.0, math.pi / 2]]))
    assert ox == pytest.approx([1.12, 1.0]) and oy == pytest.approx([2.0, 2.12]) and a.shape == (2, 4)


@pytest.fixture(scope="module")
def building():
    return synthetic_building()


def glass_corridor_scan(grid, pose, rng):
    """A 180-beam scan from ``pose`` with the truth: the lidar sees through glass."""
    angles = np.linspace(-math.pi, math.pi, 180, endpoint=False)
    ranges = simulate_scan(MarchCaster(SensorMap.from_grid(grid, ("glass",))), pose, angles, 20.0, rng)
    return Scan.from_ranges(ranges, angles, 0.05, 20.0)


def test_beam_model_prefers_the_true_pose(building):
    rng = np.random.default_rng(4)
    truth = np.array([9.0, 11.6, 0.3])
    scan = glass_corridor_scan(building, truth, rng)
    caster = MarchCaster(SensorMap.from_grid(building))
    offsets = np.array([[0, 0, 0], [0.3, 0, 0], [0, 0.3, 0], [0, -0.3, 0], [0, 0, 0.1], [-0.5, 0, 0]])
    for combination in ("cube_sum", "product"):
        w = beam_log_weights(caster, truth + offsets, scan, BeamModelParams(combination=combination))
        assert np.argmax(w) == 0 and np.all(w[1:] < w[0])


def test_class_aware_model_explains_a_scan_through_glass_better(building):
    # near the curtain wall the class-blind model expects the glass and is surprised by the
    # returns from the garden wall behind it; the class-aware model expects exactly those
    rng = np.random.default_rng(5)
    truth = np.array([12.0, 12.2, 1.2])
    scan = glass_corridor_scan(building, truth, rng)
    sem = MarchCaster(SensorMap.from_grid(building, ("glass",)))
    blind = MarchCaster(SensorMap.class_blind(building))
    params = BeamModelParams(combination="product")
    w_sem = beam_log_weights(sem, truth[None], scan, params)[0]
    w_blind = beam_log_weights(blind, truth[None], scan, params)[0]
    assert w_sem - w_blind > 20  # e^20 times more likely under the semantic map


def test_likelihood_field_ignores_transparent_cells(building):
    sem = LikelihoodField(SensorMap.from_grid(building, ("glass",)), 2.0)
    blind = LikelihoodField(SensorMap.class_blind(building), 2.0)
    # just south of the curtain wall: the glass is 0.5 m away (cell centre to cell centre), the
    # nearest wall a lidar sees (drywall at y = 10.2) 2.2 m -> capped at 2.0
    assert float(blind.distance_at(12.0, 12.4)) == pytest.approx(0.5, abs=1e-6)
    assert float(sem.distance_at(12.0, 12.4)) == pytest.approx(2.0)
    assert float(sem.distance_at(-5.0, 0.0)) == 2.0  # outside the map: the cap
    # end points of a scan through glass land on the garden wall: the semantic field explains them
    rng = np.random.default_rng(6)
    truth = np.array([12.0, 12.2, 1.2])
    scan = glass_corridor_scan(building, truth, rng)
    params = LikelihoodFieldParams(combination="product")
    w_sem = likelihood_field_log_weights(sem, truth[None], scan, params)[0]
    w_shift = likelihood_field_log_weights(sem, (truth + [0.4, -0.3, 0.05])[None], scan, params)[0]
    assert w_sem > w_shift
    with pytest.raises(ValueError, match="laser_likelihood_max_dist"):
        LikelihoodFieldParams(max_dist=-1.0)


@pytest.mark.parametrize("model", ["beam", "likelihood_field"])
@pytest.mark.parametrize("combination", ["product", "cube_sum"])
def test_per_beam_values_of_a_subset_combine_as_the_subset_scan(building, model, combination):
    # the AMCL casts once per update and weighs both the whole scan and the scan without its
    # clutter from the same per-beam values: a subset of the columns must give the subset's weights
    from semantic_amcl.sensors import beam_values, likelihood_field_values
    rng = np.random.default_rng(7)
    truth = np.array([12.0, 12.2, 1.2])
    scan = glass_corridor_scan(building, truth, rng)
    scan = Scan.from_ranges(np.where(np.arange(len(scan)) % 7 == 0, 20.0, scan.ranges), scan.angles, 0.05, 20.0)
    assert scan.is_max.sum() >= 20  # the likelihood field skips these: they must not count either way
    poses = truth + rng.normal(0.0, [0.3, 0.3, 0.1], (25, 3))
    keep = rng.random(len(scan)) < 0.6
    smap = SensorMap.from_grid(building, ("glass",))
    if model == "beam":
        target, params, values, weights = MarchCaster(smap), BeamModelParams(combination=combination), beam_values, beam_log_weights
    else:
        target, params = LikelihoodField(smap, 2.0), LikelihoodFieldParams(combination=combination)
        values, weights = likelihood_field_values, likelihood_field_log_weights
    pz = values(target, poses, scan, params)
    assert pz.shape == (25, len(scan))
    np.testing.assert_allclose(combine_beams(pz, combination), weights(target, poses, scan, params), rtol=1e-12)
    np.testing.assert_allclose(combine_beams(pz[:, keep], combination),
                               weights(target, poses, scan.select(keep), params), rtol=1e-12)


def test_clutter_filter_drops_only_readings_shorter_than_the_map_predicts():
    from semantic_amcl.sensors import ClutterParams, clutter_beams
    from semantic_amcl.sensors.clutter import belief_sample, short_probability
    c = ClutterParams()
    expected = np.array([[5.0, 5.0, 5.0, 5.0, 2.0, 30.0], [5.2, 4.9, 5.1, 5.0, 2.1, 30.0]])
    # a person at 0.8 m; a reading 0.2 m short (noise); on the wall; 4 m beyond the wall (through
    # it: the pose is wrong, never clutter); a max reading; a person where the map has nothing
    measured = np.array([0.8, 4.8, 5.0, 9.0, 1.0, 1.2])
    p = short_probability(measured, expected, sigma=0.2)
    assert p[0] > 0.999 and p[1] < 0.9 and p[2] < 0.7 and p[3] < 1e-6
    drop = clutter_beams(measured, expected, 0.2, c)
    assert drop.tolist() == [True, False, False, False, True, True]
    # the belief must agree: a beam short for one of two equally weighted poses only is kept
    split, two = np.array([[5.0, 3.0], [0.9, 3.0]]), np.array([0.8, 3.0])
    assert not clutter_beams(two, split, 0.2, c).any()
    assert clutter_beams(two, split, 0.2, c, weights=[1.0, 0.0]).tolist() == [True, False]
    # nearly every beam short: the pose, not the world, is more likely wrong: none dropped
    assert not clutter_beams(np.full(6, 0.5), expected, 0.2, c).any()
    five_of_six = np.array([0.5, 0.5, 0.5, 0.5, 0.5, 30.0])
    assert clutter_beams(five_of_six, expected, 0.2, c).sum() == 5
    assert not clutter_beams(five_of_six, expected, 0.2, ClutterParams(max_share=0.8)).any()
    # the belief sample: deterministic, heavy particles picked in proportion
    w = np.array([0.0, 0.7, 0.0, 0.3])
    picks = belief_sample(w, 10)
    assert picks.tolist() == belief_sample(w, 10).tolist() and set(picks) == {1, 3} and (picks == 1).sum() == 7
    with pytest.raises(ValueError, match="laser_clutter_probability"):
        ClutterParams(probability=0.2)
    from scipy.special import ndtr
    from semantic_amcl.sensors.clutter import normal_cdf
    x = np.linspace(-8, 8, 3201)
    assert np.abs(normal_cdf(x) - ndtr(x)).max() < 2e-7
