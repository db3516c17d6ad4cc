"""The UWB locator serving a fleet: each kept sample remembers the robot whose tag measured it,
and an anchor's estimate names the robots whose ranges it used (uwb_equipment.collector)."""
import math

import numpy as np
import pytest

from uwb_equipment.collector import CollectorParams, RangeCollector

ANCHOR = (3.52, -2.72, 1.86)
TAG_Z = 0.78


def winding(n, phase=0.0):
    """A winding drive past the anchor; ``phase`` shifts it so two robots drive apart."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([0.5 + 4.5 * s, 1.2 * np.sin(3.0 * np.pi * s + phase)])


def feed(collector, robot, path, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    for x, y in path:
        measured = math.dist((x, y, TAG_Z), ANCHOR) + rng.normal(0.0, noise)
        collector.add("id38", x, y, TAG_Z, measured, robot)


def test_two_robots_ranges_locate_one_anchor_and_the_estimate_names_both():
    collector = RangeCollector(CollectorParams(min_positions=70))
    feed(collector, "jackal2", winding(200, phase=np.pi), noise=0.05, seed=1)
    feed(collector, "jackal1", winding(200), noise=0.05, seed=2)
    assert collector.ready("id38")
    estimate = collector.estimate("id38", ANCHOR[2])
    assert estimate.robots == ("jackal1", "jackal2")  # sorted, each once
    assert estimate.fit.n == collector.count("id38")
    assert math.dist(estimate.fit.xy, ANCHOR[:2]) < 0.05


def test_a_lone_robots_estimate_names_no_robot():
    collector = RangeCollector(CollectorParams(min_positions=20))
    for x, y in winding(200):
        collector.add("id38", x, y, TAG_Z, math.dist((x, y, TAG_Z), ANCHOR))  # no robot: the lone one
    estimate = collector.estimate("id38", ANCHOR[2])
    assert estimate.robots == ()
    assert math.dist(estimate.fit.xy, ANCHOR[:2]) < 0.01


def test_only_robots_whose_samples_were_kept_are_named():
    # jackal2 drives the same path just after jackal1: its positions are within min_spacing of
    # jackal1's, so none of its samples is kept and its ranges are not in the estimate
    collector = RangeCollector(CollectorParams(min_positions=20))
    path = winding(200)
    feed(collector, "jackal1", path)
    kept = collector.count("id38")
    feed(collector, "jackal2", path + 0.01)
    assert collector.count("id38") == kept
    assert collector.estimate("id38", ANCHOR[2]).robots == ("jackal1",)


def test_samples_dropped_beyond_max_positions_no_longer_name_their_robot():
    collector = RangeCollector(CollectorParams(min_positions=20, max_positions=60))
    feed(collector, "jackal1", winding(60))
    feed(collector, "jackal2", winding(200, phase=np.pi))  # pushes all of jackal1's out
    assert collector.count("id38") == 60
    assert collector.estimate("id38", ANCHOR[2]).robots == ("jackal2",)


def test_a_survey_count_names_the_robots_of_the_samples_it_takes():
    collector = RangeCollector(CollectorParams(min_positions=20))
    feed(collector, "jackal1", winding(100))
    feed(collector, "jackal2", winding(100, phase=np.pi))
    estimate = collector.estimate("id38", ANCHOR[2], count=12)  # taken evenly along both drives
    assert estimate.fit.n == 12 and estimate.robots == ("jackal1", "jackal2")


def test_solve_is_the_fit_of_estimate_and_clear_forgets_the_robots():
    collector = RangeCollector(CollectorParams(min_positions=20))
    feed(collector, "jackal1", winding(200))
    fit = collector.solve("id38", ANCHOR[2])
    assert np.allclose(fit.xy, collector.estimate("id38", ANCHOR[2]).fit.xy)
    collector.clear("id38")
    feed(collector, "jackal2", winding(200, phase=np.pi))
    assert collector.estimate("id38", ANCHOR[2]).robots == ("jackal2",)


def test_an_anchor_with_no_samples_still_fails_clearly():
    with pytest.raises(ValueError, match="no ranges collected"):
        RangeCollector().estimate("nobody", 1.8)
