"""AMCL on real laser data: the Intel Research Lab log (CARMEN, 910 scans of 180 beams).

The map is built from the same log (bim_map_merge's CARMEN reader and log-odds mapper, 0.05 m);
the log's corrected poses are the ground truth. The log has no raw odometry, so the odometry is
synthetic: the true increments between scans (median 0.67 m) with Gaussian noise of 5 % of the
distance along, 1.5 % across, 2 % of the rotation plus 0.4 mrad per m, accumulated (it drifts;
semantic_amcl_helpers.noisy_odometry). Readings >= 40 m (the SICK's 81.83 m "no return"
included) are max readings. The map has no classes: this is the class-blind filter, i.e. what
ROS amcl would do, on real data.
"""
import numpy as np
import pytest

from conftest import shared_path
from semantic_amcl.amcl import Amcl, AmclParams
from semantic_amcl_helpers import REAL_LOGS, noisy_odometry, position_errors, real_log

#: odometry noise the filter assumes: 2x the std dev of the synthetic noise (alpha3 = 0.0025 exact)
ALPHAS = dict(odom_alpha1=0.01, odom_alpha2=0.01, odom_alpha3=0.01, odom_alpha4=0.01)


@pytest.fixture(scope="module")
def intel():
    log, grid, scans = real_log(shared_path("data", "logs", REAL_LOGS["intel"]))
    odom = noisy_odometry(log.poses, np.random.default_rng(0))
    return grid, log.poses, odom, scans


def test_tracks_the_whole_log(intel):
    grid, truth, odom, scans = intel
    assert len(scans) == 910 and len(scans[0]) == 180
    amcl = Amcl(AmclParams(max_particles=1000, laser_max_beams=30, **ALPHAS), grid, seed=1)
    amcl.initialize(truth[0], np.diag([0.5 ** 2, 0.5 ** 2, 0.3 ** 2]))  # 0.5 m / 0.3 rad spread
    e = position_errors(amcl, truth, odom, scans)
    # measured: mean 0.064, median 0.052, p95 0.16, max 0.35 m; odometry alone drifts by metres
    assert e.mean() < 0.15 and np.percentile(e, 95) < 0.4 and e.max() < 1.0
    drift = np.hypot(*(odom[:, :2] - truth[:, :2] - (odom[0, :2] - truth[0, :2])).T)
    assert drift.max() > 2.0  # the filter is doing the work, not the odometry


def test_global_localization_converges(intel):
    grid, truth, odom, scans = intel
    amcl = Amcl(AmclParams(max_particles=5000, laser_max_beams=30, **ALPHAS), grid, seed=2)
    amcl.global_localization()
    assert amcl.estimate.n_clusters > 100 and amcl.localizing_globally
    assert np.hypot(*(amcl.estimate.mean[:2] - truth[0, :2])) > 1.0  # the spread cloud says nothing yet
    e = position_errors(amcl, truth[:90], odom[:90], scans[:90])
    # measured: within 0.5 m from scan 0-8 (10 seeds of bench/amcl_real.py), then within 0.15 m
    assert e[-20:].max() < 0.3
    assert not amcl.localizing_globally  # converged: the full likelihood again, no forced injection


#: a crowd (issue 34) where the robot turns near scan 353: people 0.4-1.5 m around it, not in the map
CROWD = [(353, 370)]


def crowd_run(intel, **params):
    """Scans 333-419 with the crowd, from the true pose at 333, as bench/amcl_real.py --crowds runs
    the launch configuration (config/amcl.yaml: product beams, recovery_*), 1000 particles."""
    from semantic_amcl.sensors import Scan
    from semantic_amcl_helpers import REAL_LOG_MAX_RANGE, crowd_ranges
    import os
    import yaml
    grid, truth, odom, scans = intel
    first, end = 333, 420
    angles = scans[0].angles
    ranges = np.array([s.ranges for s in scans[first:end]])
    crowded, shares = crowd_ranges(ranges, angles, truth[first:end], [(a - first, b - first) for a, b in CROWD],
                                   np.random.default_rng(0))
    config = os.path.join(os.path.dirname(__file__), "..", "..", "src", "semantic_amcl", "config", "amcl.yaml")
    with open(config) as f:
        values = {k: v for k, v in yaml.safe_load(f).items() if k.startswith(("recovery_", "laser_clutter"))}
    values.update(max_particles=1000, min_particles=100, laser_max_beams=30, laser_beam_combination="product",
                  **ALPHAS, **params)
    amcl = Amcl(AmclParams.from_dict(values), grid, seed=4)
    amcl.initialize(truth[first], np.diag([0.01, 0.01, 0.003]))
    return shares[0], position_errors(amcl, truth[first:end], odom[first:end],
                                      [Scan.from_ranges(r, angles, 0.0, REAL_LOG_MAX_RANGE) for r in crowded])


def test_a_crowd_around_the_robot_does_not_throw_the_filter_off(intel):
    """Measured: max 0.2 m with the launch configuration; the same crowd threw the filter as it was
    (no clutter filter, a collapse of the tracked cloud taken at once) tens of metres away."""
    share, e = crowd_run(intel)
    assert 0.4 <= share <= 0.8  # of the beams, during the crowd's scans
    assert e.max() < 0.5


def test_without_the_clutter_filter_the_crowd_throws_it_off(intel):
    """What keeps the test above meaningful: the crowd does throw the filter off without the
    clutter filter and the confirmation of a collapse."""
    _, e = crowd_run(intel, laser_clutter_filter=False, recovery_collapse_updates=1)
    assert e.max() > 2.0
