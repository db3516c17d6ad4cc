"""The merger's decisions without ROS (bim_map_merge.merger_core): prior, snapshots, coverage,
change reports, where the building and the known changes come from."""
import datetime as dt
import types

import numpy as np
import pytest

from birs_planner import bim
from birs_planner.grid.gridmap import GridMap
from bim_map_merge import change_detection as cd
from bim_map_merge import change_tracker as ct
from bim_map_merge.inverse_sensor_model import SensorModelParams
from bim_map_merge.log_odds import LogOddsParams
from bim_map_merge.merger_core import MergerCore

RES = 0.05


class Log:
    def __init__(self):
        self.lines = []

    def info(self, fmt, *args):
        self.lines.append(("info", fmt % args))

    def warn(self, fmt, *args):
        self.lines.append(("warn", fmt % args))

    def error(self, fmt, *args):
        self.lines.append(("error", fmt % args))


CLOCK = types.SimpleNamespace(now=lambda: dt.datetime(2026, 12, 1, tzinfo=dt.timezone.utc))


def room_grid(size=6.0, wall=100):
    """A free square room of ``size`` m with walls all round."""
    n = int(round(size / RES))
    occ = np.full((n, n), wall, dtype=np.int8)
    occ[4:-4, 4:-4] = 0
    return GridMap(occ, RES, (0.0, 0.0))


def core(tmp_path=None, snapshot_period=0.0, session="s1", log=None):
    return MergerCore(LogOddsParams(), SensorModelParams(), cd.ChangeDetectionParams(), ct.TrackerParams(), CLOCK,
                      log or Log(), snapshot_file=str(tmp_path / "m.snapshot.npz") if tmp_path else "",
                      session=session, snapshot_period=snapshot_period)


def clearing_scan(c, x=3.0, y=3.0, stamp=1.0):
    angles = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    c.integrate_scan((x, y, 0.0), angles, np.full(angles.size, 1.5), 30.0, stamp)


def test_a_prior_is_set_once_per_content_and_a_new_one_restarts_the_merge():
    log = Log()
    c = core(log=log)
    assert c.grid_to_publish() is None and not c.reset()
    assert c.set_prior(room_grid(), "test map")
    assert log.lines[-1] == ("info", "merger: prior test map: 120 x 120 cells at 0.050 m")
    assert not c.set_prior(room_grid(), "test map")  # the same content: nothing to do
    assert c.grid_to_publish() is not None and c.grid_to_publish() is None  # once per change
    clearing_scan(c)
    assert c.snapshot_due and c.grid_to_publish() is not None
    assert c.set_prior(room_grid(wall=90), "other map")
    assert log.lines[-1] == ("info", "merger: new prior other map: 120 x 120 cells at 0.050 m (merge restarted)")
    assert c.merged.scans == 0


def test_a_respawned_merger_of_the_same_launch_continues_from_the_snapshot(tmp_path):
    first = core(tmp_path, snapshot_period=5.0)
    first.set_prior(room_grid(), "map")
    assert first.write_snapshot() is None  # nothing merged yet, still written
    clearing_scan(first)
    assert first.snapshot_due
    assert first.write_snapshot() is None and not first.snapshot_due
    log = Log()
    again = core(tmp_path, snapshot_period=5.0, log=log)
    again.set_prior(room_grid(), "map")
    assert again.merged.scans == 1
    assert log.lines[0] == ("warn", f"merger: restarted: continuing from {tmp_path / 'm.snapshot.npz'} "
                                    "(1 scans merged, 0 change(s))")
    log = Log()
    other_launch = core(tmp_path, snapshot_period=5.0, session="s2", log=log)
    other_launch.set_prior(room_grid(), "map")
    assert other_launch.merged.scans == 0
    assert log.lines[0][0] == "info" and "merger: starting from the BIM prior (" in log.lines[0][1]


def test_no_snapshot_when_off_and_a_failed_write_stays_due(tmp_path):
    off = core(tmp_path, snapshot_period=0.0)
    off.set_prior(room_grid(), "map")
    clearing_scan(off)
    assert off.write_snapshot() is None and not (tmp_path / "m.snapshot.npz").exists()
    blocked = core(tmp_path / "missing" / "dir", snapshot_period=5.0)
    (tmp_path / "missing").write_text("a file, not a directory")
    blocked.set_prior(room_grid(), "map")
    clearing_scan(blocked)
    assert isinstance(blocked.write_snapshot(), OSError)
    assert blocked.snapshot_due


def test_reset_goes_back_to_the_prior():
    c = core()
    c.set_prior(room_grid(), "map")
    clearing_scan(c)
    c.grid_to_publish()
    assert c.reset() and c.dirty and c.snapshot_due


def test_coverage_says_why_there_is_none_and_then_measures_the_rooms():
    c = core()
    assert c.room_coverage(None) == "no map yet (waiting for the BIM map)"
    c.set_prior(room_grid(), "map")
    assert c.room_coverage(None) == "no building: the rooms are unknown"
    c.building = bim.Building(name="b", rooms=[bim.Room("R", "R", footprint=[(0, 0), (6, 0), (6, 6), (0, 6)])])
    clearing_scan(c, stamp=10.0)
    [(room, mission, total)] = c.room_coverage(None)
    assert room == "R" and 0 < total < 1 and mission == pytest.approx(total)
    assert c.room_areas[0] == (c.map_digest, c.storey)  # measured once per map (and storey)
    [(_, mission, _)] = c.room_coverage(20.0)
    assert mission == 0.0


def test_a_change_report_logs_and_asks_for_a_snapshot_only_when_changes_come_or_go():
    log = Log()
    c = core(log=log)
    change = bim.MapChange(id="chg-1", kind="new_obstacle", center=(1.0, 2.0), size=(0.5, 0.25), room_id="")
    assert c.report(types.SimpleNamespace(added=[change], cleared=[]))
    assert log.lines == [("info", "merger: new map change chg-1: new_obstacle at (1.00, 2.00), 0.50 x 0.25 m, "
                                  "room -")]
    assert c.report(types.SimpleNamespace(added=[], cleared=[change]))
    assert log.lines[-1] == ("info", "merger: map change chg-1 (new_obstacle) cleared: the area is as the BIM "
                                     "has it again")
    assert not c.report(types.SimpleNamespace(added=[], cleared=[]))
    assert c.detect() is None  # no map yet


def test_known_changes_come_from_the_database_else_the_planner_server(tmp_path):
    database = str(tmp_path / "site.birs.xml")
    change = bim.MapChange(id="chg-7", kind="new_obstacle", center=(1.0, 1.0), size=(0.5, 0.5))
    bim.save(bim.Building(name="site", storeys=[bim.Storey("st", "L0")], changes=[change], rooms=[
        bim.Room("R", "R", storey="L0", footprint=[(0, 0), (6, 0), (6, 6), (0, 6)])]), database)
    log = Log()
    c = core(log=log)
    c.load_building_and_changes(database, database, "", lambda: pytest.fail("the file is ours"), "/birs/get_building")
    assert [k.id for k in c.tracker.changes] == ["chg-7"] and c.building.name == "site" and c.storey == "L0"
    assert log.lines[-1] == ("info", f"merger: 1 known map change(s) from {database}; rooms of storey L0")

    planner = bim.Building(name="planner's", changes=[change])
    log = Log()
    c = core(log=log)
    c.load_building_and_changes("", "", "", lambda: (planner, "L1"), "/birs/get_building")
    assert c.building is planner and c.storey == "L1"
    assert log.lines[-1] == ("info", "merger: 1 known map change(s) from /birs/get_building; rooms of storey L1")

    log = Log()
    c = core(log=log)
    c.load_building_and_changes("", "", "", lambda: None, "/birs/get_building")
    assert c.building is None and c.tracker.changes == []
    assert log.lines[-1] == ("info", "merger: 0 known map change(s); rooms of storey (none)")


def test_an_unreadable_building_is_logged_and_changes_start_empty(tmp_path):
    log = Log()
    c = core(log=log)
    c.load_building_and_changes(str(tmp_path / "none.birs.xml"), "", "", lambda: None, "/birs/get_building")
    assert c.building is None and c.tracker.changes == []
    assert log.lines[-1][0] == "error"
    assert log.lines[-1][1].startswith("merger: cannot read the building: ")
    assert log.lines[-1][1].endswith(" (changes get no room; committing may fail)")
    assert c.rasterize_prior(0.05, 0.3) is None
    assert log.lines[-1] == ("error", "merger: ~rasterize_building needs ~building (or ~database)")


def test_save_map_and_the_coverage_report(tmp_path):
    c = core()
    assert c.save_map(str(tmp_path)) == (False, "no map yet (waiting for the BIM map)", "")
    assert c.coverage_report(None) == (False, "no map yet (waiting for the BIM map)", [])
    c.set_prior(room_grid(), "map")
    success, message, path = c.save_map(str(tmp_path))
    assert success and message == "120 x 120 cells saved" and path.endswith(".yaml")
    c.building = bim.Building(name="b", rooms=[bim.Room("R", "R", footprint=[(0, 0), (6, 0), (6, 6), (0, 6)]),
                                               bim.Room("Q", "Q", footprint=[(0.3, 4.8), (1, 4.8), (1, 5.5), (0.3, 5.5)])])
    assert c.coverage_report(None)[:2] == (True, "0 of 2 room(s) observed")
    clearing_scan(c)
    assert c.coverage_report(None)[:2] == (True, "1 of 2 room(s) observed")
