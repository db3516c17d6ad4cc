"""The merger's mission watch (bim_map_merge.mission_watch): what a mission records and when."""
import datetime as dt

import pytest

from birs_planner import bim
from bim_map_merge import mission_watch as mw
from merge_log import Log

T0 = dt.datetime(2026, 12, 1, 9, 0, 0, tzinfo=dt.timezone.utc)


class Clock:
    """Date clock and ROS time (s) driven by the test."""

    def __init__(self):
        self.t = 100.0

    def now(self):
        return T0 + dt.timedelta(seconds=self.t)

    def ros_time(self):
        return self.t


def building():
    """Rooms A = [0, 10] x [0, 10] and B = [10, 20] x [0, 10] (no storey)."""
    return bim.Building(name="two rooms", rooms=[
        bim.Room("A", "A", footprint=[(0, 0), (10, 0), (10, 10), (0, 10)], area_m2=100.0),
        bim.Room("B", "B", footprint=[(10, 0), (20, 0), (20, 10), (10, 10)], area_m2=100.0)])


@pytest.fixture
def rig():
    clock, log, delivered, asked = Clock(), Log(), [], []

    def coverage_since(since):
        asked.append(since)
        return [("A", 0.4, 0.9), ("B", 0.0, 0.5), ("C", 0.2, 0.2)]

    watch = mw.MissionWatch(building(), "", clock, clock.ros_time, coverage_since, delivered.append, log,
                            robot="jackal1", outcome_grace=2.0)
    return watch, clock, log, delivered, asked


def drive(watch, clock, poses, truth=None):
    for x, y in poses:
        clock.t += 1.0
        if truth is not None:
            watch.on_truth(clock.t - truth[0], x + truth[1], y)
        watch.on_pose_timer(lambda x=x, y=y: (clock.t, x, y))


def test_a_mission_records_its_rooms_distance_coverage_and_localization(rig):
    watch, clock, log, delivered, asked = rig
    watch.on_goal("B", "goal-1", 99.0)
    assert ("info", "merger: navigate mission to B started") in log.lines
    watch.on_localization(0.1)
    watch.on_localization(0.3)
    drive(watch, clock, [(5, 5), (8, 5), (12, 5), (15, 5)], truth=(0.1, 0.2))
    watch.on_result(mw.SUCCEEDED, "goal-1", "reached B", ["A", "B"])
    [mission] = delivered
    assert (mission.id, mission.kind, mission.goal, mission.outcome, mission.robot) == (
        "goal-1", "navigate", "B", "succeeded", "jackal1")
    assert [(v.room_id, v.entered, v.exited) for v in mission.visits] == [
        ("A", clock.now() - dt.timedelta(seconds=3), clock.now() - dt.timedelta(seconds=1)),
        ("B", clock.now() - dt.timedelta(seconds=1), clock.now())]
    assert mission.distance_m == pytest.approx(10.0)
    assert asked == [100.0]  # the coverage since the mission's start (ROS time)
    # rooms the lidar saw during the mission, and the rooms visited even if not seen then
    assert [(c.room_id, c.mission, c.total) for c in mission.coverage] == [("A", 0.4, 0.9), ("B", 0.0, 0.5),
                                                                            ("C", 0.2, 0.2)]
    assert (mission.position_std_mean, mission.position_std_max) == (pytest.approx(0.2), 0.3)
    assert (mission.error_mean, mission.error_max) == (pytest.approx(0.2), pytest.approx(0.2))
    assert log.lines[-1] == ("info", "merger: mission goal-1 (navigate to B) succeeded: 10.0 m, 2 room visit(s), "
                                     "coverage in 3 room(s)")


def test_a_pose_jump_is_driven_distance_and_a_new_visit_and_a_stale_truth_is_no_error(rig):
    watch, clock, log, delivered, _ = rig
    watch.on_goal("A", "", 42.0)  # no goal id: one from the stamp
    drive(watch, clock, [(2, 5), (18, 5), (2, 5)], truth=(0.6, 1.0))  # the true pose 0.6 s old: not compared
    watch.on_result(mw.ABORTED, "", "blocked", [])
    [mission] = delivered
    assert mission.id == "navigate-42.000" and mission.outcome == "failed"
    assert mission.distance_m == pytest.approx(32.0)
    assert [v.room_id for v in mission.visits] == ["A", "B", "A"]
    assert mission.error_max is None and mission.error_mean is None  # never measured


def test_without_a_running_mission_no_pose_is_asked_for(rig):
    watch, *_ = rig
    watch.on_pose_timer(lambda: pytest.fail("no mission runs: no pose lookup"))


def test_no_pose_no_visit(rig):
    watch, clock, log, delivered, _ = rig
    watch.on_goal("A", "g", 0.0)
    watch.on_pose_timer(lambda: None)
    watch.on_result(mw.SUCCEEDED, "g", "", [])
    assert delivered[0].visits == []


def test_a_superseded_mission_waits_for_its_own_outcome_then_is_aborted(rig):
    watch, clock, log, delivered, _ = rig
    watch.on_survey_status("running: A")
    survey_id = watch.survey_id
    assert survey_id == "survey-jackal1-100.000"
    watch.on_goal("B", "goal-2", 100.0)  # the survey's end is still on its way
    assert delivered == []
    watch.on_survey_status("succeeded: 3 anchors")
    [survey] = delivered
    assert (survey.id, survey.kind, survey.outcome, survey.message) == (survey_id, "survey", "succeeded", "3 anchors")
    watch.on_goal("A", "goal-3", 101.0)  # goal-2 superseded: no result comes for it
    clock.t += 1.0
    watch.on_pose_timer(lambda: None)
    assert len(delivered) == 1  # still within the grace
    clock.t += 1.5
    watch.on_pose_timer(lambda: None)
    assert [(m.id, m.outcome, m.message) for m in delivered[1:]] == [
        ("goal-2", "aborted", "superseded by the navigate mission to A")]


def test_a_result_heard_before_its_goal_ends_the_goal_when_it_begins(rig):
    watch, clock, log, delivered, _ = rig
    watch.on_result(mw.REJECTED, "goal-9", "no route", [])
    assert delivered == []
    watch.on_goal("B", "goal-9", 100.0)
    assert [(m.id, m.outcome, m.message) for m in delivered] == [("goal-9", "failed", "no route")]
    assert not watch.recorder.active


@pytest.mark.parametrize("status, outcome", [(mw.SUCCEEDED, "succeeded"), (mw.ABORTED, "failed"),
                                             (mw.REJECTED, "failed"), (mw.PREEMPTED, "aborted"),
                                             (mw.RECALLED, "aborted"), (mw.LOST, "aborted"), (1, "aborted")])
def test_goal_states_are_mission_outcomes(rig, status, outcome):
    watch, clock, log, delivered, _ = rig
    watch.on_goal("A", "g", 0.0)
    watch.on_result(status, "g", "", [])
    assert delivered[0].outcome == outcome


def test_a_survey_outcome_without_a_survey_or_an_unknown_state_is_ignored(rig):
    watch, clock, log, delivered, _ = rig
    watch.on_survey_status("succeeded: nothing ran")
    watch.on_survey_status("running: A")
    watch.on_survey_status("measuring: 2 of 3")
    assert delivered == [] and watch.recorder.active


def test_no_coverage_is_a_warning_and_an_empty_coverage():
    clock, log, delivered = Clock(), Log(), []
    watch = mw.MissionWatch(building(), "", clock, clock.ros_time, lambda since: "no map yet", delivered.append,
                            log)
    watch.on_survey_status("running: A")
    assert watch.survey_id == "survey-100.000"  # the lone robot: no name in it
    watch.on_survey_status("failed: no anchor")
    assert delivered[0].coverage == []
    assert ("warn", "merger: no coverage for the mission: no map yet") in log.lines


def test_a_mission_started_at_ros_time_zero_asks_coverage_since_the_start():
    clock, log, asked = Clock(), Log(), []
    clock.t = 0.0
    watch = mw.MissionWatch(building(), "", clock, clock.ros_time, lambda since: asked.append(since) or [],
                            lambda m: None, log)
    watch.on_goal("A", "g", 0.0)
    watch.on_result(mw.SUCCEEDED, "g", "", [])
    assert asked == [None]


def test_retry_keeps_what_the_planner_server_did_not_take_in_order(rig):
    watch, *_ = rig
    for name in ("m1", "m2", "m3"):
        watch.queue(name)
    watch.retry(lambda m: m == "m2")
    assert watch.pending == ["m1", "m3"]
    watch.retry(lambda m: True)
    assert watch.pending == []
