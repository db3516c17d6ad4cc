"""Missions (birs_planner.planning.mission), their place in the database and the mission report."""
import datetime as dt
import json
import os

import pytest

from birs_planner import bim

from birs_planner.reporting import export

from birs_planner.reporting import report

from birs_planner.ros import convert as ros_convert
from birs_planner.planning.mission import SURVEY_RUNNING, MissionRecorder, mission_id, parse_survey_status, survey_status
from birs_planner.planning.store import BuildingStore
from conftest import run_script

T0 = dt.datetime(2026, 12, 1, 9, 0, 0, tzinfo=dt.timezone.utc)


def at(seconds):
    return T0 + dt.timedelta(seconds=seconds)


def drive(building, start, goal, samples=40):
    """Poses in a straight line from room ``start``'s centre to room ``goal``'s, a second apart."""
    (x0, y0), (x1, y1) = building.room(start).center, building.room(goal).center
    return [(at(k), x0 + (x1 - x0) * k / (samples - 1), y0 + (y1 - y0) * k / (samples - 1)) for k in range(samples)]


def recorded_mission(building, coverage=()):
    storey = building.storey_name()
    recorder = MissionRecorder(building, storey)
    recorder.start("navigate", "CORRIDOR EST", "/operator_gui-1-17.5", at(0))
    for when, x, y in drive(building, "CORRIDOR OUEST", "CORRIDOR EST"):
        recorder.add_pose(when, x, y)
    for std in (0.05, 0.10, 0.15):
        recorder.add_localization(std)
    recorder.add_error(0.04)
    recorder.add_error(0.08)
    return recorder, recorder.finish(at(45), "succeeded", "reached CORRIDOR EST", coverage)


def test_the_recorder_lists_rooms_in_order_with_times_distance_and_localization(building):
    west, east = building.room("CORRIDOR OUEST"), building.room("CORRIDOR EST")
    recorder, m = recorded_mission(building, coverage=[(west.id, 0.6, 0.7), (east.id, 0.5, 0.5), ("far", 0.0, 0.2)])
    assert not recorder.active and m.id == "operator_gui-1-17.5" and m.outcome == "succeeded"
    rooms = [v.room_id for v in m.visits]
    assert rooms[0] == west.id and rooms[-1] == east.id and len(rooms) == len(set(rooms))
    assert all(v.entered is not None and v.exited is not None and v.entered <= v.exited for v in m.visits)
    assert m.visits[0].entered == at(0) and m.visits[-1].exited == at(45)
    assert all(a.exited == b.entered for a, b in zip(m.visits, m.visits[1:]))
    straight = ((east.center[0] - west.center[0]) ** 2 + (east.center[1] - west.center[1]) ** 2) ** 0.5
    assert m.distance_m == pytest.approx(straight, rel=0.01)
    assert (m.position_std_mean, m.position_std_max) == (pytest.approx(0.10), pytest.approx(0.15))
    assert (m.error_mean, m.error_max) == (pytest.approx(0.06), pytest.approx(0.08))
    # rooms the lidar saw are kept, a room neither seen during the mission nor visited is not
    assert [c.room_id for c in m.coverage] == [west.id, east.id]
    assert m.duration_s == 45.0


def test_standing_still_is_no_distance_and_missed_rooms_are_added(building):
    recorder = MissionRecorder(building, building.storey_name())
    recorder.start("survey", "CORRIDOR EST", "survey 1", at(0))
    x, y = building.room("CORRIDOR EST").center
    for k in range(50):
        recorder.add_pose(at(k), x + 0.001 * (k % 3), y)
    other = building.room("CORRIDOR OUEST").id
    m = recorder.finish(at(50), "failed", "no anchor", rooms_crossed=[other])
    assert m.distance_m == 0.0 and m.id == "survey-1"
    assert [v.room_id for v in m.visits] == [building.room("CORRIDOR EST").id, other]
    assert m.visits[1].entered is None and m.position_std_mean is None


def test_a_new_mission_ends_the_running_one_as_aborted(building):
    recorder = MissionRecorder(building, building.storey_name())
    recorder.start("navigate", "CORRIDOR EST", "a", at(0))
    ended = recorder.start("survey", "CORRIDOR EST", "b", at(5))
    assert ended.outcome == "aborted" and "superseded" in ended.message and recorder.current.id == "b"
    with pytest.raises(ValueError, match="outcome"):
        recorder.finish(at(6), "done")
    with pytest.raises(ValueError, match="kind"):
        recorder.start("patrol", "x", "c", at(7))
    assert mission_id("  ") == "mission" and mission_id("/a b/c") == "a-b-c"
    assert parse_survey_status(survey_status(SURVEY_RUNNING, "E")) == ("running", "E")
    assert parse_survey_status("failed: E: no anchor") == ("failed", "E: no anchor")


def test_missions_and_coverage_round_trip_through_the_database_and_messages(tmp_path, building):
    east = building.room("CORRIDOR EST")
    _, m = recorded_mission(building, coverage=[(east.id, 0.5, 0.75)])
    path = str(tmp_path / "site.birs.xml")
    store = BuildingStore(building, path)
    assert store.record_mission(m) == [east]
    assert east.coverage == 0.75
    # a later merge that saw less keeps the best coverage; the same id replaces the record
    m2 = bim.Mission(id="m2", kind="survey", goal=east.name, outcome="failed", robot="jackal2",
                     coverage=[bim.RoomCoverage(east.id, 0.2, 0.3)])
    assert store.record_mission(m2) == [] and east.coverage == 0.75
    again = bim.read(path)
    assert store.snapshot().missions == [m, m2]  # what the export service reports from
    assert again.missions == [m, m2] and again.room(east.id).coverage == 0.75
    assert ros_convert.mission_from_msg(ros_convert.mission_to_msg(m)) == m
    assert ros_convert.mission_from_msg(ros_convert.mission_to_msg(m2)) == m2
    bad = ros_convert.mission_to_msg(m2)
    bad.robot = "jackal 2"
    with pytest.raises(ValueError, match="mission robot"):
        ros_convert.mission_from_msg(bad)
    bad = ros_convert.mission_to_msg(m2)
    bad.coverage[0].total = 1.5
    with pytest.raises(ValueError, match="fractions"):
        ros_convert.mission_from_msg(bad)


def test_missions_are_kept_in_the_order_they_started_whatever_order_they_end(tmp_path, building):
    # a survey superseded by the next goal: its end is heard after the goal's (issue 32, seen
    # under load in bim_map_merge.test); the report must still list the survey first
    store = BuildingStore(building, str(tmp_path / "site.birs.xml"))
    goal = bim.Mission(id="goal", kind="navigate", goal="W", outcome="succeeded", started=at(10), ended=at(20))
    survey = bim.Mission(id="survey", kind="survey", goal="S2", outcome="succeeded", started=at(0), ended=at(21))
    undated = bim.Mission(id="old", kind="navigate", goal="E", outcome="aborted")
    later = bim.Mission(id="later", kind="navigate", goal="E", outcome="succeeded", started=at(30), ended=at(40))
    for m in (goal, survey, undated, later):
        store.record_mission(m)
    assert [m.id for m in bim.read(str(tmp_path / "site.birs.xml")).missions] == ["survey", "goal", "old", "later"]
    assert [m["id"] for m in report.build_report(store.snapshot(), now=at(100))["missions"]] == \
        ["survey", "goal", "old", "later"]
    # a mission that started before an undated one stays after it: only dated ones are passed
    early = bim.Mission(id="early", kind="navigate", goal="E", outcome="succeeded", started=at(5), ended=at(6))
    store.record_mission(early)
    assert [m.id for m in store.snapshot().missions] == ["survey", "goal", "old", "early", "later"]


def test_the_report_lists_missions_rooms_findings_and_shades_the_map(tmp_path, building):
    west, east = building.room("CORRIDOR OUEST"), building.room("CORRIDOR EST")
    _, m = recorded_mission(building, coverage=[(west.id, 0.6, 0.7), (east.id, 0.5, 0.5)])
    store = BuildingStore(building, str(tmp_path / "site.birs.xml"))
    store.record_mission(m)
    building.changes = [bim.MapChange(id="C1", kind="new_obstacle", center=east.center, size=(1.0, 1.0),
                                      room_id=east.id, cells=400)]
    data = report.build_report(building, now=at(100))
    assert [v["room"] for v in data["missions"][0]["visits"]][::len(m.visits) - 1] == [west.label, east.label]
    assert data["missions"][0]["visits"][0]["coverage_mission"] == 0.6
    assert data["missions"][0]["localization"]["error_max_m"] == pytest.approx(0.08)
    assert [(f["kind"], f["room"]) for f in data["findings"]] == [("new_obstacle", east.label)]
    assert {r["id"]: r["coverage"] for r in data["rooms"]}[east.id] == 0.5
    paths = report.write_report(building, str(tmp_path / "r"), now=at(100), pictures=[("follow view", b"\x89PNG")])
    assert sorted(os.path.basename(p) for p in paths) == [report.HTML_FILE, report.JSON_FILE]
    html = open(os.path.join(tmp_path, "r", report.HTML_FILE), encoding="utf-8").read()
    assert html.count("data:image/png;base64,") == 2 and "follow view" in html
    assert west.label in html and "60 %" in html and "reached CORRIDOR EST" in html
    assert json.load(open(os.path.join(tmp_path, "r", report.JSON_FILE)))["missions"][0]["id"] == m.id
    png = report.map_png(building, building.storey_name())
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_birs_export_report_and_its_bad_input(tmp_path, building):
    _, m = recorded_mission(building)
    building.missions = [m]
    database = tmp_path / "site.birs.xml"
    bim.save(building, str(database))
    out = tmp_path / "report"
    r = run_script("birs_planner", "birs_export", database, "--report", out)
    assert r.returncode == 0, r.stderr
    assert "1 mission(s)" in r.stdout and sorted(os.listdir(out)) == [report.HTML_FILE, report.JSON_FILE]
    # a report directory that is a file, and a database without rooms: an error, nothing written
    (tmp_path / "plain").write_text("x")
    r = run_script("birs_planner", "birs_export", database, "--report", tmp_path / "plain", "--bcf", tmp_path / "f.bcfzip")
    assert r.returncode == 2 and "is a file" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "empty.birs.xml").write_bytes(b"")
    r = run_script("birs_planner", "birs_export", tmp_path / "empty.birs.xml", "--report", tmp_path / "r2",
                   "--bcf", tmp_path / "f.bcfzip")
    assert r.returncode == 2 and "empty file" in r.stderr
    assert not (tmp_path / "r2").exists() and not (tmp_path / "f.bcfzip").exists()
    with pytest.raises(ValueError, match="has no rooms"):
        export.export(bim.Building(name="empty"), report_dir=str(tmp_path / "r3"))
    assert not (tmp_path / "r3").exists()


def test_the_export_service_directory_has_the_report(tmp_path, building):
    directory, files, lines = export.export_to_directory(building, str(tmp_path), "m1", now=T0)
    names = sorted(os.path.basename(f) for f in files)
    assert names == sorted([export.AS_FOUND_FILE, export.BCF_FILE, report.HTML_FILE, report.JSON_FILE])
    assert all(os.path.isfile(f) for f in files) and any("report.html" in line for line in lines)


def test_a_superseded_mission_held_back_gets_its_own_late_outcome(building):
    """The merger hears of a survey's end and of the next goal on two topics: the goal may come
    first. The survey is held back and its "succeeded" is its own, not the new goal's."""
    recorder = MissionRecorder(building, building.storey_name())
    x, y = building.room("CORRIDOR EST").center
    recorder.start("survey", "CORRIDOR EST", "survey-1", at(0))
    recorder.add_pose(at(1), x, y)
    recorder.add_pose(at(2), x + 5.0, y)
    assert recorder.start("navigate", "CORRIDOR OUEST", "goal-2", at(10), hold_for=2.0) is None
    late = recorder.finish(at(10.1), "succeeded", "E: 2 anchors", mission_id="survey-1")
    assert (late.id, late.outcome, late.message, late.distance_m) == ("survey-1", "succeeded", "E: 2 anchors", 5.0)
    assert late.ended == at(10)  # it ended when the next mission began
    assert recorder.current.id == "goal-2" and recorder.current.outcome == "aborted"  # still running
    assert recorder.release(at(20)) == []  # nothing left to release
    assert recorder.finish(at(30), "succeeded", "reached W", mission_id="goal-2").id == "goal-2"


def test_a_result_heard_before_its_goal_ends_that_goal_when_it_begins(building):
    """A busy merger may run the result's callback before the goal's (seen under load in
    bim_map_merge.test: the goal's record never came). The outcome waits for its mission."""
    recorder = MissionRecorder(building, building.storey_name())
    recorder.start("survey", "CORRIDOR EST", "survey-1", at(0))
    assert recorder.finish(at(9), "succeeded", "reached W", rooms_crossed=["r1"], mission_id="goal-2",
                           keep_early_for=2.0) is None
    assert recorder.current.id == "survey-1"  # it ends nothing else
    recorder.start("navigate", "W", "goal-2", at(10), hold_for=2.0)
    done = recorder.finish_early(at(10))
    assert (done.id, done.outcome, done.message, done.started, done.ended) == ("goal-2", "succeeded", "reached W", at(10), at(10))
    assert [v.room_id for v in done.visits] == ["r1"] and recorder.current is None
    # without an early outcome, or once it expired, the new mission runs on
    recorder.start("navigate", "E", "goal-3", at(20))
    assert recorder.finish_early(at(20)) is None and recorder.current.id == "goal-3"
    assert recorder.finish(at(21), "succeeded", mission_id="goal-4", keep_early_for=2.0) is None
    recorder.release(at(24))  # forgotten: its goal never came
    recorder.start("navigate", "E", "goal-4", at(25))
    assert recorder.finish_early(at(25)) is None and recorder.current.id == "goal-4"
    assert recorder.finish(at(26), "succeeded", mission_id="goal-5", keep_early_for=1.0) is None
    recorder.start("navigate", "E", "goal-5", at(28))  # too late (not released yet)
    assert recorder.finish_early(at(28)) is None


def test_an_outcome_for_another_mission_never_ends_the_running_one(building):
    recorder = MissionRecorder(building, building.storey_name())
    recorder.start("survey", "CORRIDOR EST", "survey-1", at(0))
    recorder.start("navigate", "CORRIDOR OUEST", "goal-2", at(10), hold_for=2.0)
    assert recorder.finish(at(10), "succeeded", mission_id="goal-1") is None  # unknown: ignored
    assert recorder.current.id == "goal-2"
    # no outcome came for the held survey: released as superseded once its time is up
    assert recorder.release(at(11)) == []
    (overdue,) = recorder.release(at(12))
    assert overdue.id == "survey-1" and overdue.outcome == "aborted" and "superseded" in overdue.message
    assert recorder.finish(at(13), "succeeded", mission_id="survey-1") is None  # too late: already recorded
    assert recorder.current.id == "goal-2"
