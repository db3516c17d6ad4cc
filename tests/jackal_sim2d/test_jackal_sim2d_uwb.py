"""jackal_sim2d UWB: Gaussian spread in line of sight, a positive NLOS bias through walls."""
import math

import numpy as np
import pytest

from jackal_sim2d import config
from jackal_sim2d.simulation import Simulation

POSE = (30.0, 28.0, 0.0)  # corridor N; the tag is at z = 0.78
LOS = config.Anchor("los", "in corridor N", 40.0, 28.0, 1.5)
THROUGH_WALL = config.Anchor("wall", "in M103, behind the wall y = 26", 30.0, 20.0, 1.5)
THROUGH_GLASS = config.Anchor("glass", "outside the curtain wall", 30.0, 31.0, 1.5)
FAR = config.Anchor("far", "24.5 m away in corridor N", 5.5, 27.0, 1.5)
SAMPLES = 2000


def measure(building, anchors, samples=SAMPLES, **uwb):
    cfg = config.SimConfig(uwb=config.UwbConfig(**uwb))
    with Simulation(building, cfg, anchors) as sim:
        return [sim.uwb.measure(POSE) for _ in range(samples)]


def by_anchor(cycles, anchor_id):
    return [m for cycle in cycles for m in cycle if m.anchor_id == anchor_id]


def test_line_of_sight_noise_has_the_configured_spread(sample_building):
    ranges = by_anchor(measure(sample_building, [LOS], range_sigma=0.1, nlos_probability=1.0), "los")
    true = math.dist((30.0, 28.0, 0.78), LOS.position)
    assert all(m.line_of_sight and m.true_range == pytest.approx(true) for m in ranges)
    errors = np.array([m.range for m in ranges]) - true
    assert errors.std() == pytest.approx(0.1, rel=0.1)
    assert abs(errors.mean()) < 4 * 0.1 / math.sqrt(SAMPLES)  # no bias in line of sight
    assert ranges[0].stddev == 0.1


def test_nlos_adds_a_positive_bias(sample_building):
    cycles = measure(sample_building, [LOS, THROUGH_WALL, THROUGH_GLASS], range_sigma=0.1,
                     nlos_probability=1.0, nlos_bias_mean=0.3)
    for anchor in (THROUGH_WALL, THROUGH_GLASS):
        ranges = by_anchor(cycles, anchor.id)
        assert not any(m.line_of_sight for m in ranges)
        errors = np.array([m.range - m.true_range for m in ranges])
        assert errors.mean() == pytest.approx(0.3, abs=0.03)
        assert np.median(errors) > 0.1
        assert errors.min() > -4 * 0.1  # the bias only lengthens ranges


def test_nlos_bias_comes_with_the_configured_probability(sample_building):
    ranges = by_anchor(measure(sample_building, [THROUGH_WALL], range_sigma=0.0, nlos_probability=0.25),
                       "wall")
    late = np.mean([m.range > m.true_range for m in ranges])
    assert late == pytest.approx(0.25, abs=0.04)


def test_no_nlos_probability_no_bias(sample_building):
    ranges = by_anchor(measure(sample_building, [THROUGH_WALL], range_sigma=0.1, nlos_probability=0.0), "wall")
    errors = np.array([m.range - m.true_range for m in ranges])
    assert abs(errors.mean()) < 4 * 0.1 / math.sqrt(SAMPLES)


def test_anchors_beyond_max_range_are_not_measured(sample_building):
    cycles = measure(sample_building, [LOS, FAR], samples=5, max_range=20.0)
    assert [[m.anchor_id for m in c] for c in cycles] == [["los"]] * 5
    cycles = measure(sample_building, [LOS, FAR], samples=1, max_range=30.0)
    assert [m.anchor_id for m in cycles[0]] == ["los", "far"]


def test_the_tag_is_at_its_configured_height(sample_building):
    overhead = config.Anchor("up", "straight above", 30.0, 28.0, 2.78)
    ranges = by_anchor(measure(sample_building, [overhead], samples=1, range_sigma=0.0, tag_height=0.78), "up")
    assert ranges[0].range == pytest.approx(2.0)
