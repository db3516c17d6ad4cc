"""Which scans the merger merges, and its count of them (bim_map_merge.scan_intake)."""
import math
import types

import numpy as np
import pytest

from bim_map_merge.pose_gate import PoseGateParams
from bim_map_merge.scan_intake import ScanCounts, beam_angles, laser_pose, why_not_scan

V = types.SimpleNamespace


def test_the_laser_pose_from_its_transform_and_an_upside_down_laser():
    yaw = 0.7
    x, y, a, mirrored = laser_pose(V(x=1.0, y=2.0, z=0.3), V(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))
    assert (x, y, mirrored) == (1.0, 2.0, False) and a == pytest.approx(yaw)
    # rolled by pi: upside down, so the beams run the other way
    *_, mirrored = laser_pose(V(x=0.0, y=0.0, z=0.0), V(x=1.0, y=0.0, z=0.0, w=0.0))
    assert mirrored
    assert beam_angles(-1.0, 0.5, 3).tolist() == [-1.0, -0.5, 0.0]
    assert beam_angles(-1.0, 0.5, 3, mirrored=True).tolist() == [1.0, 0.5, -0.0]


def test_why_a_scan_is_not_merged():
    ok = np.array([1.0, np.nan, 2.0])
    assert why_not_scan(ok, -1.0, 0.1) is None
    assert why_not_scan(np.array([]), -1.0, 0.1) == ("empty scan",)
    assert why_not_scan(np.array([np.nan, np.nan]), -1.0, 0.1) == ("every range is NaN",)
    assert why_not_scan(ok, -1.0, float("inf")) == ("bad angles (angle_min %s, angle_increment %s)",
                                                   -1.0, float("inf"))
    assert why_not_scan(ok, -1.0, 0.0)[0] == "bad angles (angle_min %s, angle_increment %s)"
    gate = PoseGateParams()
    sure = V(position_std=0.01, yaw_std=0.01, lag=0.0)
    assert why_not_scan(ok, -1.0, 0.1, sure, gate) is None
    unsure = V(position_std=100.0, yaw_std=0.01, lag=0.0)
    why = why_not_scan(ok, -1.0, 0.1, unsure, gate)
    assert why[0] == "not merged while %s" and why[1]


def test_skips_are_counted_per_robot_and_warned_at_most_every_5_s_per_reason():
    lines, now = [], [0.0]
    log = V(warn=lambda fmt, *args: lines.append(fmt % args))
    counts = ScanCounts(log, lambda: now[0])
    counts.skip("empty scan", robot="jackal1")
    counts.skip("empty scan", robot="jackal1")
    counts.skip("not merged while %s", "lost", robot="jackal2")
    now[0] = 5.0
    counts.skip("empty scan", robot="jackal1")
    counts.merged("jackal1")
    assert lines == ["merger: scan skipped (1 so far): empty scan",
                     "merger: scan skipped (1 so far): not merged while lost",
                     "merger: scan skipped (3 so far): empty scan"]
    assert counts.of("jackal1") == (1, 3) and counts.of("jackal2") == (0, 1) and counts.of("") == (0, 0)
    now[0] = 1.0  # the clock went back (a simulation restarted): warn again
    counts.skip("empty scan", robot="jackal1")
    assert len(lines) == 4
