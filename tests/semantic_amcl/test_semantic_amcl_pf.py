"""Particle-filter parts: low-variance resampling, KLD-sampling, clustering, augmented MCL, free space."""
import math

import numpy as np
import pytest

from birs_planner.grid.gridmap import GridMap
from semantic_amcl.pf import (AugmentedMcl, FreeSpaceError, FreeSpaceSampler, RecoveryParams, bin_keys, confirmation_weights,
                              cluster_labels, established_collapsed, estimate_pose, kld_prefix_length, kld_sample_count,
                              log_mean_likelihood, low_variance_resample, normalize_log_weights, occupied_bins)


def test_low_variance_resampling():
    rng = np.random.default_rng(0)
    # equal weights: every particle exactly once, in order
    assert low_variance_resample(np.full(7, 1 / 7), 7, rng).tolist() == list(range(7))
    # each particle is copied floor(M w) or ceil(M w) times
    w = np.array([0.5, 0.25, 0.125, 0.125, 0.0])
    for _ in range(20):
        counts = np.bincount(low_variance_resample(w, 10, rng), minlength=5)
        assert np.all(counts >= np.floor(10 * w)) and np.all(counts <= np.ceil(10 * w)) and counts[4] == 0
    assert normalize_log_weights([0.0, math.log(3.0), -np.inf]) == pytest.approx([0.25, 0.75, 0.0])
    assert normalize_log_weights([-np.inf, np.nan]) == pytest.approx([0.5, 0.5])


def test_kld_sample_count_formula():
    # Fox 2003 / amcl pf_resample_limit, by hand for k = 10, err 0.01, z 0.99
    b = 2 / (9 * 9)
    by_hand = math.ceil(9 / 0.02 * (1 - b + math.sqrt(b) * 0.99) ** 3)
    assert kld_sample_count(10, 0.01, 0.99, 1, 100000) == by_hand
    n = kld_sample_count(np.arange(2, 200), 0.01, 0.99, 100, 5000)
    assert np.all(np.diff(n) >= 0) and n[0] == 100 and n[-1] == 5000  # grows with bins, clamped
    assert kld_sample_count(1, 0.01, 0.99, 100, 5000) == 5000  # amcl: one bin -> max
    assert kld_sample_count(50, 0.05, 0.99, 1, 100000) < kld_sample_count(50, 0.01, 0.99, 1, 100000)


def test_kld_prefix_stops_when_enough():
    rng = np.random.default_rng(1)
    tight = rng.normal([2.0, 3.0, 0.5], [0.05, 0.05, 0.02], (5000, 3))  # one or a few bins
    spread = np.column_stack([rng.uniform(0, 40, 5000), rng.uniform(0, 40, 5000), rng.uniform(-3, 3, 5000)])
    n_tight = kld_prefix_length(bin_keys(tight[:, :3]), 0.01, 0.99, 100, 5000)
    n_spread = kld_prefix_length(bin_keys(spread), 0.01, 0.99, 100, 5000)
    assert occupied_bins(tight) <= 8 and n_tight <= 600
    assert n_spread == 5000
    k = occupied_bins(tight[:n_tight])
    assert n_tight >= kld_sample_count(k, 0.01, 0.99, 100, 5000)
    # everything in one bin: as converged as it gets -> min_particles (amcl would keep max)
    assert kld_prefix_length(np.zeros(5000, dtype=np.int64), 0.01, 0.99, 100, 5000) == 100


def test_estimate_takes_the_heaviest_cluster():
    rng = np.random.default_rng(2)
    a = rng.normal([1.0, 1.0, 0.2], [0.05, 0.05, 0.02], (300, 3))
    b = rng.normal([6.0, 4.0, -1.0], [0.05, 0.05, 0.02], (300, 3))
    poses = np.vstack([a, b])
    w = np.r_[np.full(300, 0.7 / 300), np.full(300, 0.3 / 300)]
    labels, n = cluster_labels(poses)
    assert n == 2 and len(set(labels[:300])) == 1 and labels[0] != labels[-1]
    est = estimate_pose(poses, w)
    assert est.mean[:2] == pytest.approx([1.0, 1.0], abs=0.02) and est.weight == pytest.approx(0.7)
    assert est.n_clusters == 2 and np.sqrt(est.cov[0, 0]) == pytest.approx(0.05, abs=0.01)
    every = estimate_pose(poses, w, estimate_from="all")
    assert every.mean[:2] == pytest.approx([0.7 * 1 + 0.3 * 6, 0.7 * 1 + 0.3 * 4], abs=0.03)


def test_estimate_heading_wraps_around():
    rng = np.random.default_rng(3)
    yaw = np.r_[rng.uniform(math.pi - 0.1, math.pi, 100), rng.uniform(-math.pi, -math.pi + 0.1, 100)]
    poses = np.column_stack([rng.normal(0, 0.05, 200), rng.normal(0, 0.05, 200), yaw])
    labels, n = cluster_labels(poses)
    assert n == 1  # the 350-360 deg and 0-10 deg bins are neighbours
    est = estimate_pose(poses, np.ones(200))
    assert abs(abs(est.mean[2]) - math.pi) < 0.02 and est.cov[2, 2] < 0.01


def test_augmented_mcl_injection():
    rec = AugmentedMcl(RecoveryParams(0.001, 0.1))
    for _ in range(50):
        rec.update(math.log(30.0))
    assert rec.injection_probability == 0.0
    for _ in range(10):  # the fit collapses (kidnapped): the fast average falls below the slow one
        rec.update(math.log(2.0))
    p = rec.injection_probability
    assert 0.5 < p < 1.0
    rec.update(math.log(30.0))  # a hypothesis fits again: injection stops at once
    assert rec.injection_probability == 0.0
    for _ in range(10):
        rec.update(math.log(2.0))
    assert rec.injection_probability > 0.5
    rec.after_injection()  # the fast average restarts from the slow one: no injection at once ...
    assert rec.injection_probability == 0.0
    rec.update(math.log(2.0))  # ... but the long-run fit is remembered: a lasting bad fit injects again
    assert 0.0 < rec.injection_probability < 0.2
    off = AugmentedMcl(RecoveryParams(0.0, 0.0))
    off.update(0.0)
    off.update(-10.0)
    assert off.injection_probability == 0.0
    with pytest.raises(ValueError, match="recovery_alpha_fast"):
        RecoveryParams(0.001, 1.5)
    assert log_mean_likelihood([0.5, 0.5], [math.log(2.0), math.log(4.0)]) == pytest.approx(math.log(3.0))


def test_confirmation_weights_keep_injected_hypotheses_on_probation():
    w = np.array([0.05, 0.05, 0.6, 0.3])  # particles 2, 3: injected, on probation, heavier than the rest
    young = np.array([False, False, True, True])
    capped = confirmation_weights(w, young, max_share=0.3)
    assert capped.sum() == pytest.approx(1.0) and capped[young].sum() == pytest.approx(0.3)
    assert capped[2] / capped[3] == pytest.approx(2.0)  # within each group the ranking is kept
    assert capped[0] == pytest.approx(capped[1]) == pytest.approx(0.35)
    # below the share, nothing changes
    assert np.array_equal(confirmation_weights(np.array([0.4, 0.4, 0.1, 0.1]), young, 0.3),
                          [0.4, 0.4, 0.1, 0.1])
    # the established particles are ruled out by the scans (kidnapped), confirmed: the newcomers take over
    ruled_out = np.array([1e-12, 1e-12, 0.5, 0.5 - 2e-12])
    assert np.array_equal(confirmation_weights(ruled_out, young, 0.3, hand_over=True), ruled_out)
    assert np.array_equal(confirmation_weights(w, np.zeros(4, dtype=bool), 0.3), w)
    # a collapse not yet confirmed over several updates (a crowd fakes one in one scan): still capped
    held = confirmation_weights(ruled_out, young, 0.3)
    assert held[young].sum() == pytest.approx(0.3) and held[~young].sum() == pytest.approx(0.7)
    assert np.all(held[~young] > 0)
    assert established_collapsed(ruled_out, young, 1e-9) and not established_collapsed(w, young, 1e-9)
    assert not established_collapsed(w, np.zeros(4, dtype=bool), 1e-9)


def test_free_space_sampler():
    occ = np.full((20, 30), -1, dtype=np.int8)
    occ[5:10, 10:20] = 0
    occ[7, 15] = 100
    grid = GridMap(occ, 0.1, (1.0, 2.0))
    poses = FreeSpaceSampler(grid).sample(2000, np.random.default_rng(4))
    col, row = grid.world_to_cell(poses[:, 0], poses[:, 1])
    assert np.all(grid.free_mask()[row, col])
    assert poses[:, 2].min() < -3 and poses[:, 2].max() > 3
    with pytest.raises(FreeSpaceError):
        FreeSpaceSampler(GridMap(np.full((5, 5), 100, dtype=np.int8), 0.1)).sample(3, np.random.default_rng(0))


def test_tempering_keeps_the_effective_sample_size():
    from semantic_amcl.pf import effective_sample_size, tempering_exponent
    assert effective_sample_size(np.full(10, 0.1)) == pytest.approx(10.0)
    assert effective_sample_size([1.0, 0.0, 0.0]) == pytest.approx(1.0)
    rng = np.random.default_rng(3)
    log_prior = np.log(np.full(1000, 1e-3))
    sharp = rng.normal(-300.0, 40.0, 1000)  # a product of beams: tens of nats between particles
    beta = tempering_exponent(log_prior, sharp, 0.5)
    assert 0.0 < beta < 0.1
    ess = effective_sample_size(normalize_log_weights(log_prior + beta * sharp))
    assert ess == pytest.approx(500, rel=0.02)  # the largest beta that keeps half the cloud
    assert effective_sample_size(normalize_log_weights(log_prior + sharp)) < 5  # untempered: a handful
    flat = rng.normal(-1.0, 0.01, 1000)
    assert tempering_exponent(log_prior, flat, 0.5) == 1.0  # nothing to temper
    assert tempering_exponent(log_prior, sharp, 0.0) == 1.0  # off
    with_dead = sharp.copy()
    with_dead[:100] = -np.inf  # poses in walls stay impossible at any beta
    beta = tempering_exponent(log_prior, with_dead, 0.5)
    w = normalize_log_weights(log_prior + beta * with_dead)
    assert w[:100].sum() == 0.0 and effective_sample_size(w) >= 449


def test_converged_needs_one_heavy_tight_cluster():
    from semantic_amcl.pf import converged
    from semantic_amcl.pf.estimate import PoseEstimate
    tight, wide = np.diag([0.04, 0.01, 0.01]), np.diag([1.0, 0.01, 0.01])
    assert converged(PoseEstimate(np.zeros(3), tight, 0.95, 2))
    assert not converged(PoseEstimate(np.zeros(3), tight, 0.5, 2))  # other clusters still weigh
    assert not converged(PoseEstimate(np.zeros(3), wide, 1.0, 1))  # 1 m standard deviation
    assert not converged(None)
