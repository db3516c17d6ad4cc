"""The merger on a building of several storeys (bim_map_merge.storeys, merger_core, change_tracker,
mission_watch): each storey keeps its own merged map, coverage and changes; a storey left is kept
out of memory and continued when the merger is back; a robot at a lift, and scans older than a
switch, are not merged; what the merger writes names rooms of the storey the scans were taken on."""
import datetime as dt
import math
import os

import numpy as np
import pytest

from birs_planner import bim
from bim_map_merge import change_detection as cd
from bim_map_merge import change_tracker as ct
from bim_map_merge import mission_watch as mw
from bim_map_merge import snapshot, synthetic
from bim_map_merge.inverse_sensor_model import SensorModelParams
from bim_map_merge.log_odds import LogOddsParams
from bim_map_merge.merged_map import MergedMap
from bim_map_merge.merger_core import MergerCore
from bim_map_merge.storeys import KeptStoreys, ScanGate, storey_file
from merge_log import Log

ANGLES = np.linspace(-math.pi, math.pi, 360, endpoint=False)
T0 = dt.datetime(2026, 12, 1, 9, 0, tzinfo=dt.timezone.utc)
BOX = (3.0, 5.5)  # a pallet on the ground floor only, in room A0


class Clock:
    """Date clock (changes, missions) and ROS time (s) driven by the test."""

    def __init__(self):
        self.t = 1000.0

    def now(self):
        return T0 + dt.timedelta(seconds=self.t)

    def ros_time(self):
        return self.t


def box(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


@pytest.fixture(scope="module")
def grids():
    """Level 0: synthetic.floor (rooms A0 | B0 split by a partition at x = 6); Level 1 above it:
    the same outline without the partition (one open-plan room P1). The same (x, y) is in A0
    downstairs and in P1 upstairs."""
    level0 = synthetic.floor(width=12.0, height=8.0)
    level1 = synthetic.without_cells(level0, 5.9, 0.1, 6.1, 7.9)
    return {"L0": level0, "L1": level1}


def two_storey_building():
    return bim.Building(name="two storeys", storeys=[bim.Storey("s0", "L0", 0.0), bim.Storey("s1", "L1", 3.5)],
                        rooms=[bim.Room("A0", "A0", storey="L0", footprint=box(0, 0, 6, 8), area_m2=48.0),
                               bim.Room("B0", "B0", storey="L0", footprint=box(6, 0, 12, 8), area_m2=48.0),
                               bim.Room("P1", "P1", storey="L1", footprint=box(0, 0, 12, 8), area_m2=96.0)])


def make_core(tmp_path=None, session="s1", snapshot_period=0.0, log=None, clock=None, robots=(), settle=0.0):
    core = MergerCore(LogOddsParams(), SensorModelParams(), cd.ChangeDetectionParams(), ct.TrackerParams(),
                      clock or Clock(), log or Log(), robots=robots,
                      snapshot_file=str(tmp_path / "merger.snapshot.npz") if tmp_path else "", session=session,
                      snapshot_period=snapshot_period, storey_settle=settle)
    core.building = two_storey_building()
    core.storey = "L0"
    return core


def drive(core, truth, stamp, step=1.0, seed=0, robot=""):
    """Scan the whole of ``truth`` from a lattice of poses, stamped from ``stamp`` on."""
    rng = np.random.default_rng(seed)
    for k, pose in enumerate(synthetic.drive(truth, step=step)):
        why = core.integrate_scan(pose, ANGLES, synthetic.scan(truth, pose, ANGLES, 10.0, 0.01, rng), 10.0,
                                  stamp + 0.01 * k, robot)
        assert why is None, why


def clearing_scan(core, x, y, radius, stamp, robot=""):
    """One scan seeing nothing within ``radius``: it clears a disk of that radius."""
    core.merged.sensor = SensorModelParams(max_clear_range=radius)
    try:
        return core.integrate_scan((x, y, 0.0), ANGLES, np.full(ANGLES.size, np.inf), 30.0, stamp, robot)
    finally:
        core.merged.sensor = SensorModelParams()


# -- the storeys' files, the scan gate ----------------------------------------------------------------
def test_each_storey_has_its_own_snapshot_file_next_to_the_snapshot_file():
    assert storey_file("/r/merger.snapshot.npz", "") == "/r/merger.snapshot.npz"  # a map of no storey
    level1 = storey_file("/r/merger.snapshot.npz", "Level 1")
    assert level1.startswith("/r/merger.snapshot.Level_1-") and level1.endswith(".npz")
    assert level1 != storey_file("/r/merger.snapshot.npz", "Level_1")  # told apart by the hash
    assert storey_file("/r/merger.snapshot.npz", "../../etc").startswith("/r/merger.snapshot.etc-")  # stays in /r
    assert storey_file("", "Level 1") == ""


def test_a_storey_kept_without_a_file_is_compressed_in_memory_and_restored_once(grids):
    merged = MergedMap(grids["L0"])
    merged.integrate_scan((3.0, 3.0, 0.0), ANGLES, synthetic.scan(grids["L0"], (3.0, 3.0, 0.0), ANGLES, 10.0), 10.0,
                          stamp=5.0)
    tracker = ct.ChangeTracker()
    kept = KeptStoreys("", "s1")
    assert kept.keep("L0", snapshot.take(merged, tracker, grids["L0"].digest(), "s1", storey="L0", copy=False)) is None
    cells = grids["L0"].occupancy.size
    assert 0 < kept.memory_bytes() < cells  # under a byte a cell: the map is mostly the prior
    assert kept.where("L0").startswith("memory (")
    again = MergedMap(grids["L0"])
    assert kept.restore("L0", again, tracker, grids["L0"].digest()) is None
    np.testing.assert_array_equal(again.log_odds, merged.log_odds)
    np.testing.assert_array_equal(again.observed_at, merged.observed_at)
    assert kept.memory_bytes() == 0  # the live map has it now
    assert "nothing kept" in kept.restore("L0", MergedMap(grids["L0"]), tracker, grids["L0"].digest())


def test_a_robot_at_a_lift_is_not_merged_until_the_switch_or_the_end_of_its_request():
    gate = ScanGate(["jackal1", "jackal2"], settle=0.5)
    assert gate.on_lift_request("jackal1", True, "LIFT A", "L0", "L1") == "jackal1"
    assert gate.why_not("jackal1", 10.0) == ("not merged while %s is at lift %s: between storeys", "jackal1",
                                              "LIFT A (L0 -> L1)")
    assert gate.why_not("jackal2", 10.0) is None  # the other robot is not in the lift
    assert gate.on_lift_request("robot9", True, "LIFT A", "L0", "L1") is None  # not one this merger merges
    assert gate.on_lift_request("jackal1", False, "LIFT A", "L0", "L1") == "jackal1"
    assert gate.why_not("jackal1", 10.0) is None  # out of the lift: merged again
    gate.on_lift_request("jackal2", True, "LIFT A", "L0", "L1")
    gate.storey_switched(20.0)  # it arrived: merged again, but not what it saw before (or just after)
    assert gate.at_lift == {}
    assert gate.why_not("jackal2", 19.9)[0].startswith("taken before the storey switch settled")
    assert gate.why_not("jackal2", 20.4) is not None and gate.why_not("jackal2", 20.5) is None
    lone = ScanGate([])
    assert lone.on_lift_request("jackal", True, "L", "L0", "L1") == ""  # a lone robot's request is its own
    assert lone.why_not("", 1.0)[1] == "the robot"


# -- changes per storey -----------------------------------------------------------------------------
def test_a_change_is_matched_and_cleared_only_on_its_own_storey(grids):
    truth0 = synthetic.with_box(grids["L0"], BOX, (0.6, 0.4))
    building = two_storey_building()
    tracker = ct.ChangeTracker()
    merged0 = MergedMap(grids["L0"])
    for pose in synthetic.drive(truth0, step=1.0):
        merged0.integrate_scan(pose, ANGLES, synthetic.scan(truth0, pose, ANGLES, 10.0), 10.0)
    [pallet] = tracker.update(merged0, cd.detect(merged0), building, T0, storey="L0").added
    assert pallet.room_id == "A0" and tracker.storeys[pallet.id] == "L0"
    # upstairs the same spot is free and seen free: the pallet below is not cleared by it
    merged1 = MergedMap(grids["L1"])
    for pose in synthetic.drive(grids["L1"], step=1.0):
        merged1.integrate_scan(pose, ANGLES, synthetic.scan(grids["L1"], pose, ANGLES, 10.0), 10.0)
    assert cd.agrees_with_bim(merged1, pallet.kind, pallet.center, pallet.size, tracker.detection, 0.5)
    assert not tracker.update(merged1, cd.detect(merged1), building, T0, storey="L1").changed
    assert [c.id for c in tracker.changes_on("L0")] == [pallet.id] and tracker.changes_on("L1") == []
    # a box upstairs at the same spot is a change of its own (of P1), with the next id
    truth1 = synthetic.with_box(grids["L1"], BOX, (0.6, 0.4))
    merged1b = MergedMap(grids["L1"])
    for pose in synthetic.drive(truth1, step=1.0):
        merged1b.integrate_scan(pose, ANGLES, synthetic.scan(truth1, pose, ANGLES, 10.0), 10.0)
    [upstairs] = tracker.update(merged1b, cd.detect(merged1b), building, T0, storey="L1").added
    assert upstairs.id != pallet.id and upstairs.room_id == "P1"
    assert len(tracker.changes) == 2 and tracker.changes_on(None) == tracker.changes


def test_known_changes_are_on_their_rooms_storey_and_those_in_no_room_on_the_start_storey(tmp_path):
    core = make_core()
    database = str(tmp_path / "site.birs.xml")
    bim.save(bim.Building(**{**vars(two_storey_building()), "changes": [
        bim.MapChange(id="chg1", kind="new_obstacle", center=(3.0, 5.5), size=(0.5, 0.5), room_id="P1"),
        bim.MapChange(id="chg2", kind="new_obstacle", center=(30.0, 30.0), size=(0.5, 0.5), room_id="")]}), database)
    core.load_building_and_changes(database, database, "L0", lambda: pytest.fail("the file is ours"), "planner")
    assert core.tracker.storeys == {"chg1": "L1", "chg2": "L0"}
    assert [c.id for c in core.changes] == ["chg2"]  # those published and answered: the active storey's


# -- the merger core switching storeys --------------------------------------------------------------------
def test_the_merger_keeps_each_storey_apart_and_continues_one_it_comes_back_to(tmp_path, grids):
    log = Log()
    core = make_core(tmp_path, log=log)
    assert core.set_prior(grids["L0"], "/semantic_map", "L0", now=0.0)
    drive(core, synthetic.with_box(grids["L0"], BOX, (0.6, 0.4)), stamp=1.0)
    [pallet] = core.detect().added
    level0 = core.merged.log_odds.copy(), core.merged.scans
    assert core.room_coverage(None)[0][0] == "A0"

    assert core.set_prior(grids["L1"], "/semantic_map", "L1", now=10.0)
    kept_file = storey_file(str(tmp_path / "merger.snapshot.npz"), "L0")
    assert os.path.exists(kept_file) and core.kept.memory_bytes() == 0  # nothing of L0 in memory
    assert ("info", f"merger: storey L0 -> L1: L0 kept in {kept_file} ({level0[1]} scans merged)") in log.lines
    assert log.lines[-2] == ("info", "merger: storey L1 starts from its BIM prior (no snapshot at "
                                     f"{storey_file(str(tmp_path / 'merger.snapshot.npz'), 'L1')})")
    assert core.storey == "L1" and core.merged.scans == 0 and core.merged.prior is grids["L1"]
    assert np.array_equal(core.grid_to_publish().occupancy[grids["L1"].world_to_cell(6.0, 5.0)[::-1]], 0)
    assert core.changes == [] and core.coverage_report(None) == (True, "0 of 1 room(s) observed", [("P1", 0.0, 0.0)])
    drive(core, grids["L1"], stamp=11.0, step=1.5)
    assert not core.detect().changed  # the pallet downstairs is neither seen nor cleared here
    assert [c.id for c in core.tracker.changes] == [pallet.id]

    assert core.set_prior(grids["L0"], "/semantic_map", "L0", now=20.0)
    assert log.lines[-2] == ("info", f"merger: back on storey L0: continuing its merged map ({level0[1]} scans merged)")
    np.testing.assert_array_equal(core.merged.log_odds, level0[0])  # not one scan of L1 in it
    assert [c.id for c in core.changes] == [pallet.id]
    assert not core.set_prior(grids["L0"], "/semantic_map", "L0", now=21.0)  # the same map again: nothing to do


def test_scans_older_than_the_switch_and_a_robot_at_the_lift_are_not_merged(grids):
    core = make_core(settle=0.5, robots=("jackal1", "jackal2"))
    core.set_prior(grids["L0"], "/semantic_map", "L0", now=0.0)
    assert clearing_scan(core, 3.0, 3.0, 2.0, 1.0, "jackal1") is None
    core.lift_request("jackal1", True, "LIFT A", "L0", "L1")
    assert clearing_scan(core, 3.0, 3.0, 2.0, 2.0, "jackal1")[0].startswith("not merged while %s is at lift")
    assert clearing_scan(core, 9.0, 3.0, 2.0, 2.0, "jackal2") is None
    core.set_prior(grids["L1"], "/semantic_map", "L1", now=5.0)
    # queued before the switch (or while the robot is still arriving): not on the new storey's map
    assert clearing_scan(core, 3.0, 3.0, 2.0, 4.9, "jackal2")[0].startswith("taken before the storey switch")
    assert clearing_scan(core, 3.0, 3.0, 2.0, 5.2, "jackal1") is not None
    assert clearing_scan(core, 3.0, 3.0, 2.0, 5.6, "jackal1") is None  # arrived: merged on L1
    assert core.merged.scans == 1
    assert core.log.lines[1] == ("info", "merger: scans of jackal1 not merged: at lift LIFT A (L0 -> L1)")


def test_an_unusable_prior_of_a_new_storey_leaves_no_map_rather_than_the_old_one(grids):
    core = make_core()
    core.set_prior(grids["L0"], "/semantic_map", "L0")
    core.sensor_params = SensorModelParams(transparent_classes=("unobtainium",))  # makes MergedMap refuse it
    assert not core.set_prior(grids["L1"], "/semantic_map", "L1")
    assert core.merged is None and core.storey == "L1"
    assert core.integrate_scan((3.0, 3.0, 0.0), ANGLES, np.ones(ANGLES.size), 10.0, 1.0) == (
        "no map of storey %s yet", "L1")


def test_a_respawned_merger_continues_its_storey_and_keeps_the_changes_of_the_others(tmp_path, grids):
    first = make_core(tmp_path, snapshot_period=5.0)
    first.set_prior(grids["L0"], "/semantic_map", "L0")
    drive(first, synthetic.with_box(grids["L0"], BOX, (0.6, 0.4)), stamp=1.0)
    [pallet] = first.detect().added
    level0_scans = first.merged.scans
    first.set_prior(grids["L1"], "/semantic_map", "L1")
    clearing_scan(first, 3.0, 3.0, 2.0, 50.0)
    assert first.write_snapshot() is None  # the active storey's, to its own file
    assert os.path.exists(first.snapshot_path) and first.snapshot_path != first.kept.path("L0")

    log = Log()
    again = make_core(tmp_path, snapshot_period=5.0, log=log)  # same launch: same session
    again.set_prior(grids["L1"], "/semantic_map", "L1")
    assert again.merged.scans == 1
    assert [c.id for c in again.tracker.changes] == [pallet.id] and again.tracker.storeys[pallet.id] == "L0"
    assert log.texts("warn") == [f"merger: restarted: continuing from {again.snapshot_path} (1 scans merged, "
                                 "1 change(s)); the changes of storey(s) L0 kept too"]
    again.set_prior(grids["L0"], "/semantic_map", "L0")
    assert again.merged.scans == level0_scans  # what the merger before the respawn kept of L0

    other_launch = make_core(tmp_path, session="s2", snapshot_period=5.0)
    other_launch.set_prior(grids["L1"], "/semantic_map", "L1")
    assert other_launch.merged.scans == 0 and other_launch.tracker.changes == []


# -- what the merger writes: rooms of the storey the scans were taken on (issue 37) ------------------------
def test_a_mission_that_rides_the_lift_records_rooms_and_coverage_of_each_storey_and_the_database_too(
        tmp_path, grids):
    clock = Clock()
    core = make_core(clock=clock)
    core.set_prior(grids["L0"], "/semantic_map", "L0", now=clock.t)
    delivered = []
    watch = mw.MissionWatch(core.building, core.storey, clock, clock.ros_time, core.room_coverage, delivered.append,
                            Log(), robot="jackal1")
    core.storey_listeners.append(watch.change_storey)
    watch.on_goal("P1", "goal-1", clock.t)
    clock.t += 1
    watch.on_pose_timer(lambda: (clock.t, 3.0, 3.0))  # in A0
    drive(core, synthetic.with_box(grids["L0"], BOX, (0.6, 0.4)), stamp=clock.t)
    [pallet] = core.detect().added
    clock.t += 10
    switched_at = clock.now()
    core.set_prior(grids["L1"], "/semantic_map", "L1", now=clock.t)  # the lift arrived upstairs
    clock.t += 1
    watch.on_pose_timer(lambda: (clock.t, 3.0, 3.0))  # the same spot, upstairs: P1
    clearing_scan(core, 3.0, 3.0, 2.0, clock.t)
    clock.t += 1
    watch.on_result(mw.SUCCEEDED, "goal-1", "arrived", ["A0", "P1"])
    [mission] = delivered
    assert [(v.room_id, v.exited) for v in mission.visits][:1] == [("A0", switched_at)]
    assert [v.room_id for v in mission.visits] == ["A0", "P1"]
    coverage = {c.room_id: c for c in mission.coverage}
    assert set(coverage) == {"A0", "B0", "P1"}
    assert coverage["A0"].total > 0.9  # the drive downstairs, measured on the ground floor's map
    assert coverage["P1"].total == pytest.approx(math.pi * 2.0 ** 2 / 96.0, rel=0.1)  # one disk upstairs only

    database = str(tmp_path / "site.birs.xml")
    bim.save(two_storey_building(), database)
    core.record_in_database(mission, database)
    assert core.commit_to_database(database) == 1
    saved = bim.read(database)
    assert saved.changes[0].id == pallet.id and saved.changes[0].room_id == "A0"  # not P1, above it
    rooms = {r.id: r for r in saved.rooms}
    assert rooms["A0"].coverage > 0.9 and rooms["P1"].coverage < 0.2
    assert [v.room_id for v in saved.missions[0].visits] == ["A0", "P1"]


def test_merge_coverage_keeps_the_best_of_each_room():
    assert mw.merge_coverage([("A", 0.2, 0.5), ("B", 0.1, 0.1)], [("A", 0.4, 0.3)], []) == [
        ("A", 0.4, 0.5), ("B", 0.1, 0.1)]


def test_a_storey_whose_file_cannot_be_written_is_kept_in_memory_and_a_fleets_observers_with_it(tmp_path, grids):
    blocked = tmp_path / "not a directory"
    blocked.write_text("a file")
    log = Log()
    core = MergerCore(LogOddsParams(), SensorModelParams(), cd.ChangeDetectionParams(), ct.TrackerParams(), Clock(),
                      log, robots=("jackal1", "jackal2"), snapshot_file=str(blocked / "merger.snapshot.npz"),
                      session="s1")
    core.storey = "L0"
    core.set_prior(grids["L0"], "/semantic_map", "L0")
    clearing_scan(core, 3.0, 3.0, 2.0, 1.0, "jackal2")
    seen_by = core.merged.observed_by.copy()
    core.set_prior(grids["L1"], "/semantic_map", "L1")
    assert log.texts("warn")[0].startswith(f"merger: cannot write {core.kept.path('L0')} (")
    assert log.texts("warn")[0].endswith("storey L0 is kept in memory")
    assert 0 < core.kept.memory_bytes() < grids["L0"].occupancy.size / 4  # compressed: under 0.25 byte a cell
    core.set_prior(grids["L0"], "/semantic_map", "L0")
    np.testing.assert_array_equal(core.merged.observed_by, seen_by)
    assert core.merged.robots_observing((0, seen_by.shape[0], 0, seen_by.shape[1])) == ["jackal2"]
