"""Graceful under CPU starvation: AMCL's time budget, the follower's localization gate and the
merger's pose gate (the pure parts; tests/integration/e2e_scenario.test runs them under a CPU hog)."""
import math

import numpy as np
import pytest

from bim_map_merge.pose_gate import PoseGateParams, why_not_merge
from birs_planner.navigation.follower import FollowerParams, localization_speed_scale
from semantic_amcl.amcl import Amcl, AmclParams
from semantic_amcl.budget import BudgetParams, UpdateBudget
from semantic_amcl.sensors import Scan


def budget(**kw):
    return UpdateBudget(BudgetParams(**kw), max_beams=60, max_particles=5000, min_particles=500)


def test_late_updates_shrink_beams_and_cloud_down_to_the_floors_then_grow_back():
    b = budget(update_time_budget=0.1)
    assert b.limits() == (60, 5000)
    assert b.observe(0.25, 0.0)  # too slow
    assert b.limits() == (42, 3500)
    for _ in range(20):
        b.observe(0.05, 0.3)  # fast, but every scan had waited: still late
    assert b.limits() == (20, 1000) and b.late_updates == 21  # min_beams; 0.2 x 5000
    assert not b.observe(0.07, 0.0)  # on budget but not under half of it: held
    assert b.limits() == (20, 1000)
    for _ in range(40):
        b.observe(0.01, 0.01)
    assert b.limits() == (60, 5000)


def test_the_budget_never_goes_below_min_particles_and_can_be_turned_off():
    b = UpdateBudget(BudgetParams(budget_min_scale=0.01), 60, 1000, 800)
    for _ in range(30):
        b.observe(1.0, 1.0)
    assert b.limits()[1] == 800
    off = budget(update_time_budget=0.0)
    assert not off.observe(5.0, 5.0) and off.limits() == (60, 5000)
    with pytest.raises(ValueError, match="budget_shrink"):
        BudgetParams(budget_shrink=1.5)


def test_amcl_honours_the_budget_on_an_update(sample_building):
    from birs_planner.grid.rasterize import rasterize
    grid = rasterize(sample_building, resolution=0.1)
    amcl = Amcl(AmclParams(min_particles=100, max_particles=3000), grid=grid, seed=1)
    amcl.initialize((2.0, 15.0, 0.0), np.diag([0.04, 0.04, 0.01]))
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    scan = Scan.from_ranges(np.full(360, 3.0), angles, 0.1, 30.0)
    result = amcl.update((0.0, 0.0, 0.0), scan, max_beams=20, max_particles=400)
    assert result.updated and result.n_particles <= 400
    # the budget's 20 beams, less those the clutter filter left out (a constant 3 m is no room)
    assert amcl._beams == 20 and len(amcl._last_scan) + result.clutter_beams == 20


def test_the_follower_slows_with_an_unsure_localization_and_stops_when_it_is_lost_or_silent():
    p = FollowerParams()
    assert localization_speed_scale(p, 0.05, 0.3) == (1.0, "")
    share, why = localization_speed_scale(p, 0.25, 0.0)
    assert 0.3 < share < 1.0 and "slowed" in why
    assert localization_speed_scale(p, 0.5, 0.0)[0] == 0.0
    share, why = localization_speed_scale(p, 0.05, 1.2)  # driven 1.2 m without an AMCL update
    assert share == 0.0 and "starved or hung" in why
    assert localization_speed_scale(p, None, 0.0) == (1.0, "")
    with pytest.raises(ValueError):
        FollowerParams(slow_pose_std=0.5, stop_pose_std=0.4)


@pytest.mark.parametrize("std, yaw_std, lag, merged", [
    (0.03, 0.005, 0.1, True),   # tracking as usual
    (0.09, 0.009, 0.86, True),  # the worst seen on a saturated machine
    (0.40, 0.005, 0.1, False),  # a blown-up cloud
    (0.03, 0.10, 0.1, False),   # unsure heading
    (0.03, 0.005, 1.4, False),  # 1.4 s behind, as in the starved demo run
])
def test_the_merger_merges_only_scans_taken_while_the_localization_is_sure_and_current(std, yaw_std, lag, merged):
    assert (why_not_merge(PoseGateParams(), std, yaw_std, lag) is None) == merged
