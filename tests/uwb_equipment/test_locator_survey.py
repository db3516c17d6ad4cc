"""The locator's survey state machine (uwb_equipment.survey_run) and its located-equipment
decisions (uwb_equipment.locating), with fake ports: no ROS master."""
import threading
import types

import numpy as np
import pytest

from birs_planner.grid.gridmap import GridMap
from uwb_equipment.anchors import AnchorTable
from uwb_equipment.collector import CollectorParams, RangeCollector
from uwb_equipment.locating import Locating, anchor_table, checked_loss, positive_number, range_collector
from uwb_equipment.survey_run import (GOAL_TIMED_OUT, SurveyRunner, drive_waypoints,
                                      interrupted_survey, survey_positions, survey_robot, waypoint_poses)
from locator_log import Log


class ServiceDown(Exception):
    pass


class Item(types.SimpleNamespace):
    pass


ANCHOR = (3.0, 2.0, 1.8)


def room_grid():
    occupancy = np.zeros((120, 160), dtype=np.int8)  # 8 x 6 m at 5 cm
    occupancy[[0, -1], :] = occupancy[:, [0, -1]] = 100
    return GridMap(occupancy, 0.05)


class Ports:
    """The node's side of a survey: records every call; the drive feeds ranges of one anchor."""

    def __init__(self, claim=(True, "claimed"), locating=None, release=(True, "released")):
        self.calls, self.claim, self.release = [], claim, release
        self.locating = locating
        self.in_progress = None

    def mark_in_progress(self, info):
        self.calls.append(("mark", info))
        self.in_progress = info

    def clear_in_progress(self):
        self.calls.append(("clear",))
        self.in_progress = None

    def start_mission(self, robot, room, share_room):
        self.calls.append(("claim", robot, room, share_room))
        if isinstance(self.claim, Exception):
            raise self.claim
        return self.claim

    def release_mission(self, robot):
        self.calls.append(("release", robot))
        return self.release

    def publish_status(self, robot, state, text):
        self.calls.append(("status", robot, state, text))

    def report(self, outcome, room, text, robot):
        self.calls.append(("report", outcome, room, text, robot))

    def building(self):
        room = types.SimpleNamespace(storey="L1", label="M1 (Office)", footprint=[(0, 0), (8, 0), (8, 6), (0, 6)],
                                     name="Office", id="M1")

        def lookup(name):
            if name != "M1":
                raise KeyError(f"no room {name!r}; known: M1")
            return room
        return types.SimpleNamespace(room=lookup), "L1"

    def free_space_grid(self, timeout):
        return room_grid()

    def robot_xy(self, robot):
        return (1.0, 1.0)

    def drive(self, waypoints, robot):
        self.calls.append(("drive", len(waypoints)))
        rng = np.random.default_rng(1)
        for k, (x, y) in enumerate(waypoints[:-1]):
            nx, ny = waypoints[k + 1]
            for t in np.linspace(0.0, 1.0, 40):
                px, py = x + t * (nx - x), y + t * (ny - y)
                r = np.linalg.norm([px - ANCHOR[0], py - ANCHOR[1], 0.3 - ANCHOR[2]]) + rng.normal(0, 0.02)
                self.locating.add_sample("a1", ANCHOR[2], px, py, 0.3, r, "jackal1")
        return len(waypoints)


def make_locating(log, surveying=lambda: False, register=None):
    published = []

    def make_item(anchor_id, anchor_z, estimate):
        cov = estimate.fit.covariance_xy
        return Item(id=anchor_id, quality="good", covariance_xy=cov, room_id="", xy=estimate.fit.xy)

    def better(new, previous):
        return (np.trace(np.reshape(new.covariance_xy, (2, 2))) < np.trace(np.reshape(previous.covariance_xy, (2, 2))),
                "the new estimate is less certain")

    registered = []

    def default_register(item):
        registered.append(item.id)
        return True, "M1", "stored"

    loc = Locating(RangeCollector(CollectorParams(min_positions=20)), AnchorTable({}, 1.8), make_item, better,
                   lambda item, located: published.append(item), register or default_register, log,
                   register_service="/birs/register_equipment", register_errors=(ServiceDown,),
                   surveying=surveying, now=lambda: 100.0)
    loc.published_items, loc.registered = published, registered
    return loc


def make_runner(claim=(True, "claimed"), robots=("jackal1", "jackal2"), default_robot=""):
    log = Log()
    runner = None
    loc = make_locating(log, surveying=lambda: runner.running)
    ports = Ports(claim=claim, locating=loc)
    runner = SurveyRunner(ports, loc, log, default_robot, robots, clearance=0.5, lane_spacing=2.0,
                          plan_service="/birs/plan_semantic_path", reserve_service="/birs/reserve_passage",
                          errors=(ServiceDown,))
    return runner, ports, loc, log


# -- request checks -----------------------------------------------------------------------------------
def test_survey_robot_choice_and_refusals():
    assert survey_robot("", "jackal1", ["jackal1", "jackal2"]) == "jackal1"
    assert survey_robot("jackal2", "jackal1", ["jackal1", "jackal2"]) == "jackal2"
    assert survey_robot("", "", []) == ""
    with pytest.raises(ValueError, match="not one of ~robots"):
        survey_robot("robot9", "", ["jackal1"])
    with pytest.raises(ValueError, match="name the robot that drives the survey"):
        survey_robot("", "", ["jackal1"])


def test_survey_positions():
    assert survey_positions(0) == 70
    assert survey_positions(12) == 12
    with pytest.raises(ValueError, match=r"positions must be at least 4 \(or 0 for 70\), got 3"):
        survey_positions(3)


def test_interrupted_survey_text():
    room, robot, text = interrupted_survey({"room": "M104", "robot": "jackal1", "positions": 70})
    assert (room, robot) == ("M104", "jackal1")
    assert text.startswith("survey of M104 aborted: the locator restarted during it")
    assert interrupted_survey("garbage")[:2] == ("?", "")


def test_waypoint_poses_face_the_next_waypoint():
    poses = waypoint_poses([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)])
    assert [round(p[2], 3) for p in poses] == [0.0, round(np.pi / 2, 3), 0.0]


def test_drive_waypoints_skips_failed_ones():
    log = Log()
    answers = iter([None, GOAL_TIMED_OUT, "aborted by the planner", None])
    assert drive_waypoints([(0, 0), (1, 0), (2, 0), (3, 0)], lambda x, y, yaw: next(answers), log) == 2
    assert log.texts("warn") == ["survey waypoint 2/4 (1.00, 0.00) timed out; skipping it",
                                 "survey waypoint 3/4 (2.00, 0.00) not reached (aborted by the planner); skipping it"]
    assert drive_waypoints([(0, 0), (1, 0)], lambda *a: None, log, stopped=lambda: True) == 0


# -- the survey's phases ------------------------------------------------------------------------------
def test_survey_succeeds_registers_and_reports_in_order():
    runner, ports, loc, log = make_runner()
    outcome = runner.start("M1", 30, False, "jackal1")
    assert outcome.success, outcome.message
    assert [e.id for e in outcome.equipment] == ["a1"]
    assert np.hypot(*(np.asarray(outcome.equipment[0].xy) - ANCHOR[:2])) < 0.2
    assert outcome.equipment[0].room_id == "M1"  # registered before the answer
    assert loc.registered == ["a1"] and not loc.pending
    kinds = [c[0] for c in ports.calls]
    assert kinds == ["mark", "claim", "status", "drive", "release", "clear", "report"]
    assert ports.calls[0] == ("mark", {"room": "M1", "positions": 30, "robot": "jackal1"})
    assert ports.calls[2] == ("status", "jackal1", "running", "M1")
    assert ports.calls[-1][:3] == ("report", "succeeded", "M1")
    assert outcome.message.startswith("Office: reached ")
    assert "located 1 anchor(s) (a1)" in outcome.message
    assert not runner.running and ports.in_progress is None
    assert loc.collector.anchors() == [] or loc.collector.count("a1") == 0  # ranges forgotten


def test_no_live_locating_while_surveying():
    runner, ports, loc, log = make_runner()
    runner.running = True
    for k in range(60):
        x, y = (k % 8) * 0.5 + 0.5, (k // 8) * 0.5 + 0.5
        loc.add_sample("a1", 1.8, x, y, 0.3, float(np.hypot(x - 3, y - 2)), "")
    assert not loc.located
    runner.running = False
    loc.add_sample("a1", 1.8, 7.5, 5.5, 0.3, float(np.hypot(4.5, 3.5)), "")
    assert "a1" in loc.located


def test_room_claimed_refuses_without_report():
    runner, ports, loc, log = make_runner(claim=(False, "M1 is held by jackal2's mission"))
    outcome = runner.start("M1", 0, False, "jackal1")
    assert not outcome.success and outcome.message == "M1 is held by jackal2's mission"
    assert [c[0] for c in ports.calls] == ["mark", "claim", "clear"]  # no status, no release, no report
    assert log.texts("warn") == ["survey of 'M1' by jackal1 refused: M1 is held by jackal2's mission"]
    assert not runner.running


def test_unanswered_planner_surveys_unclaimed():
    runner, ports, loc, log = make_runner(claim=ServiceDown("timeout"))
    outcome = runner.start("M1", 30, False, "jackal1")
    assert outcome.success
    assert "release" not in [c[0] for c in ports.calls]
    assert log.texts("warn")[0] == ("cannot claim M1 for jackal1's survey via /birs/plan_semantic_path (timeout); "
                                    "surveying without a claim")


def test_lone_robot_claims_nothing():
    runner, ports, loc, log = make_runner(robots=())
    assert runner.start("M1", 30, False, "").success
    assert not [c for c in ports.calls if c[0] in ("claim", "release")]


def test_bad_requests_are_refused_before_anything():
    runner, ports, loc, log = make_runner()
    assert runner.start("M1", 0, False, "robot9").message == "robot 'robot9' is not one of ~robots (jackal1, jackal2)"
    runner.running = True
    assert runner.start("M1", 0, False, "jackal1").message == "a survey is already running"
    assert ports.calls == []


def test_failures_are_reported_and_the_claim_released():
    runner, ports, loc, log = make_runner()
    outcome = runner.start("M9", 0, False, "jackal1")
    assert not outcome.success and outcome.message == "no room 'M9'; known: M1"
    assert log.texts("error") == ["survey of 'M9' failed: no room 'M9'; known: M1"]
    assert [c[0] for c in ports.calls] == ["mark", "claim", "status", "release", "clear", "report"]
    assert ports.calls[-1][:2] == ("report", "failed")
    outcome = runner.start("M1", 2, False, "jackal1")
    assert outcome.message == "positions must be at least 4 (or 0 for 70), got 2"


def test_a_bug_in_a_port_fails_the_survey_only():
    runner, ports, loc, log = make_runner()
    ports.drive = lambda waypoints, robot: 1 / 0
    outcome = runner.start("M1", 0, False, "jackal1")
    assert not outcome.success and outcome.message.startswith("internal error: ZeroDivisionError")
    assert not runner.running and ports.calls[-1][:2] == ("report", "failed")


def test_report_interrupted_releases_the_claim():
    runner, ports, loc, log = make_runner()
    runner.report_interrupted({"room": "M104", "robot": "jackal2"})
    assert [c[0] for c in ports.calls] == ["release", "report"]
    assert ports.calls[1][1:3] == ("aborted", "M104")
    assert log.texts("error")[0].startswith("survey of M104 aborted")


# -- located equipment --------------------------------------------------------------------------------
def feed(loc, anchor_id="a1", noise=0.02, seed=0, n=20):
    rng = np.random.default_rng(seed)
    for k in range(n):
        x, y = 0.5 + (k % 5) * 1.2, 0.5 + (k // 5) * 1.2
        loc.add_sample(anchor_id, 1.8, x, y, 0.3, float(np.linalg.norm([x - 3, y - 2, -1.5])) + rng.normal(0, noise), "")


def test_worse_estimate_keeps_the_previous_one():
    log = Log()
    loc = make_locating(log)
    feed(loc, noise=0.01)
    first = loc.located["a1"]
    feed(loc, noise=0.3, seed=2)
    assert loc.located["a1"] is first
    assert any("keeping the previous estimate" in t for t in log.texts("info"))
    assert len(loc.published_items) == 1


def test_registration_retry_and_refusal():
    log = Log()
    answers = [ServiceDown("no service"), (False, "", "unknown room")]

    def register(item):
        answer = answers.pop(0)
        if isinstance(answer, Exception):
            raise answer
        return answer
    loc = make_locating(log, register=register)
    feed(loc)
    loc.register_pending()
    assert loc.pending["a1"][1] == 105.0  # retried after the retry period
    assert log.texts("warn")[-1] == ("cannot register a1 via /birs/register_equipment (no service); "
                                     "retrying every 5 s")
    loc.register_pending()  # not due yet
    assert answers
    loc.now = lambda: 106.0
    loc.register_pending()
    assert not loc.pending and log.texts("error") == ["the planner refused equipment a1: unknown room"]


def test_check_range_drops_bad_ranges_and_warns_once():
    log = Log()
    loc = make_locating(log)
    loc.anchors = AnchorTable({}, None)
    assert loc.check_range(" ", 1.0) is None
    assert loc.check_range("a1", float("nan")) is None
    assert loc.check_range("a1", 1.0) is None and loc.check_range("a1", 2.0) is None
    assert len([t for t in log.texts("warn") if t.startswith("cannot locate anchor a1")]) == 1
    loc.anchors = AnchorTable({}, 1.75)
    assert loc.check_range(" a2 ", 1.0) == ("a2", 1.75)
    assert loc.check_range("a2", 1.0) == ("a2", 1.75)
    assert len([t for t in log.texts("warn") if "assuming the default" in t]) == 1


def test_parameter_helpers():
    assert positive_number("2.5") == 2.5
    assert positive_number(-1) is None and positive_number("x") is None and positive_number(float("inf")) is None
    log = Log()
    table = anchor_table("", {"a1": 2.1}, "", log)
    assert table.height("a1") == (2.1, True) and table.default_z is None
    table = anchor_table("", {}, "high", log)
    assert table.default_z == 1.75 and log.texts("error")[0].startswith("bad ~default_anchor_z")


def test_lock_is_shared():
    lock = threading.Lock()
    log = Log()
    loc = Locating(RangeCollector(), AnchorTable({}, 1.8), None, None, None, None, log, lock=lock)
    runner = SurveyRunner(Ports(), loc, log, lock=lock)
    assert loc.lock is runner.lock is lock


def test_ranges_wait_for_the_tag_position():
    from uwb_equipment.locating import DROP
    log = Log()
    loc = make_locating(log)
    for k in range(3):
        loc.wait_for_tf(types.SimpleNamespace(range=1.0 + k), "a1", 1.8, "")
    answers = {1.0: (0.0, 0.0, 0.3), 2.0: None, 3.0: DROP}
    loc.match_waiting(lambda msg, anchor_id, robot: answers[msg.range])
    assert loc.collector.count("a1") == 1 and [m.range for m, *_ in loc.waiting] == [2.0]
    loc.match_waiting(lambda msg, anchor_id, robot: 1 / 0)  # a bug is logged, never raised
    assert log.texts("error")[0].startswith("processing UWB ranges failed unexpectedly: ZeroDivisionError")


def test_a_bad_loss_or_collector_parameter_falls_back_to_the_default_and_says_so():
    log = Log()
    assert checked_loss("cauchy", log) == "cauchy" and not log.lines
    assert checked_loss("l3", log) == "soft_l1"
    assert "~loss must be one of" in log.texts("error")[0] and "'l3'" in log.texts("error")[0]
    collector = range_collector(0.2, 30.0, 500.0, log)
    assert (collector.params.min_spacing, collector.params.min_positions, collector.params.max_positions) == (0.2, 30, 500)
    fallback = range_collector(0.2, 3000, 500, log)  # more positions needed than kept: refused
    assert fallback.params == CollectorParams() and "bad collector parameters" in log.texts("error")[-1]
