"""AMCL on real laser data: the Freiburg building 079 log (CARMEN, 4791 scans of 360 beams).

Set up as the Intel test (test_semantic_amcl_intel.py): map built from the log at 0.05 m, the
corrected poses as truth, synthetic drifting odometry, 1000 particles, 30 beams. Its long,
self-similar corridors are where a random pose injected by augmented MCL can fit one scan better
than the true one. Before injected hypotheses were put on probation (AmclParams
recovery_probation_updates) and the fast average reset after each injection
(recovery_reset), one such pose took over the cloud at scan 451 with odometry seed 0
and the likelihood field: the estimate jumped 22.6 m and was lost for 120 scans (max error
33.5 m), while the same run without injection stayed within 0.41 m.
"""
import numpy as np
import pytest

from conftest import shared_path
from semantic_amcl.amcl import Amcl, AmclParams
from semantic_amcl_helpers import REAL_LOGS, noisy_odometry, position_errors, real_log

ALPHAS = dict(odom_alpha1=0.01, odom_alpha2=0.01, odom_alpha3=0.01, odom_alpha4=0.01)


@pytest.fixture(scope="module")
def freiburg():
    log, grid, scans = real_log(shared_path("data", "logs", REAL_LOGS["freiburg"]))
    return grid, log.poses, scans


def tracking_errors(freiburg, seed, **params):
    grid, truth, scans = freiburg
    odom = noisy_odometry(truth, np.random.default_rng(seed))
    amcl = Amcl(AmclParams(max_particles=1000, laser_max_beams=30, laser_model_type="likelihood_field",
                           laser_beam_combination="product", **ALPHAS, **params), grid, seed=seed + 1)
    amcl.initialize(truth[0], np.diag([0.25, 0.25, 0.09]))
    return position_errors(amcl, truth, odom, scans)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_tracked_robot_is_never_lost(freiburg, seed):
    """The whole log, augmented MCL on (0.001 / 0.1): never more than 0.5 m off. Measured with
    probation: max 0.41 / 0.32 / 0.40 m, mean 0.079 m (and < 0.5 m over 10 seeds, every laser
    model and beam combination, on this log and Intel's: bench/amcl_real.py)."""
    e = tracking_errors(freiburg, seed)
    assert len(e) == 4791  # scans; the filter updates on 1651 of them (every 0.2 m or 30 deg)
    assert e.max() < 0.5 and e.mean() < 0.1


def test_without_probation_and_reset_an_injected_pose_takes_over(freiburg):
    """The scenario above still reproduces with the filter as it was, no probation, no reset of
    the averages after an injection and no clutter filter (what keeps the test above meaningful):
    the estimate is lost by more than 5 m after scan 451. (The clutter filter alone keeps
    this run tracked: max 0.26 m.)"""
    e = tracking_errors(freiburg, 0, recovery_probation_updates=0, recovery_reset="none", laser_clutter_filter=False)
    assert e[:440].max() < 0.5 and e[451:].max() > 5.0


def global_errors(freiburg, seed, scans=150, **params):
    """Global localization as bench/amcl_real.py runs it (5000 particles over the whole map, the
    launch configuration's likelihood-picked, refined injection), over the first ``scans``."""
    grid, truth, all_scans = freiburg
    odom = noisy_odometry(truth, np.random.default_rng(seed))
    amcl = Amcl(AmclParams(max_particles=5000, laser_max_beams=30, laser_beam_combination="product",
                           recovery_candidates=10, recovery_refine=20, **ALPHAS, **params), grid, seed=seed + 1)
    amcl.global_localization()
    return position_errors(amcl, truth[:scans], odom[:scans], all_scans[:scans]), amcl


def test_global_localization_finds_the_robot_on_a_large_real_map(freiburg):
    """5000 particles over Freiburg 079's 410 m2 of free space hold on average less than one
    particle within 0.5 m and 0.2 rad of the robot. The default beam model (product) then handed
    the cloud to the best few of the first scan, wherever they were, and converged in 0 of 3
    runs; tempering plus injection of scan-picked poses while localizing globally (pf.tempering)
    converges on 10 of 10 seeds it was not tuned on (bench/amcl_real.py --first-seed 200).
    Seed 100 is one of those the filter without them lost (14.9 m off at scan 150)."""
    e, amcl = global_errors(freiburg, 100)
    assert e[0] > 1.0 and e[-30:].max() < 0.3
    assert not amcl.localizing_globally  # converged: tracking with the full likelihood


def test_global_localization_without_tempering_and_injection_is_lost(freiburg):
    """What keeps the test above meaningful: the same run without them ends metres away."""
    e, amcl = global_errors(freiburg, 100, global_ess_fraction=0.0, global_injection_share=0.0)
    assert e[-1] > 2.0
