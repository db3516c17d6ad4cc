"""Driving a scan campaign (birs_planner.planning.campaign_run) with fake hooks: when a room's turn
ends and how, what is saved and when, cancelling, max_duration, resuming, two robots; and how the
follower's abort messages are classified (navigation.legs.failure_kind)."""
import copy
import datetime as dt
import threading
from types import SimpleNamespace

import pytest

from birs_planner.model.campaign import (ACTIVE, CANCELLED, DONE, FINISHED, NOT_REACHED, PENDING, SKIPPED_CLOSED,
                                         SKIPPED_HAZARD, SKIPPED_UNREACHABLE, TIMED_OUT, Campaign, CampaignRoom)
from birs_planner.navigation.legs import FOLLOWER_RESTARTED, PLANNER_UNAVAILABLE, failure_kind, route_refusal
from birs_planner.planning.campaign_run import (BLOCKED, HAZARD, PREEMPTED, RESTARTED, RETRIES, UNREACHABLE,
                                                CampaignRunner, Drive, not_reached_reason, summary)

T0 = dt.datetime(2026, 12, 1, 9, 0, tzinfo=dt.timezone.utc)
VIEWPOINTS = [(1.0, 1.0), (2.0, 1.0), (3.0, 1.0)]


class FakeHooks:
    """The runner's hooks, recording every call. ``coverage[room]``: the measured coverage after
    0, 1, 2, ... viewpoint drives in that room (the last value stays); ``navigate[room]``: the
    Drive of each navigate call in turn (then arrivals); ``drives[(x, y)]``: a viewpoint drive's
    Drive (default: arrived, 1 m); ``cancel_when(hooks)`` / ``elapsed_s(hooks)``: the clock of
    cancel and max_duration, from what was called so far."""

    def __init__(self, coverage=None, navigate=None, drives=None, cancel_when=None, elapsed_s=None):
        self.coverage_script = coverage or {}
        self.navigate_script = {k: list(v) for k, v in (navigate or {}).items()}
        self.drive_script = drives or {}
        self.cancel_when = cancel_when or (lambda hooks: False)
        self.elapsed_s = elapsed_s or (lambda hooks: 0.0)
        self.lock = threading.Lock()
        self.calls = []  # (hook name, args)
        self.saves = []  # deep copies of the campaign at each save
        self.driven = {}  # room -> viewpoint drives so far
        self.room_of_point = {}
        self.clock = T0

    def _record(self, name, *args):
        with self.lock:
            self.calls.append((name, args))

    def called(self, name):
        return [args for n, args in self.calls if n == name]

    def navigate(self, robot, room_id, confirm_hazard):
        self._record("navigate", robot, room_id, confirm_hazard)
        script = self.navigate_script.get(room_id)
        return script.pop(0) if script else Drive("", "arrived", 5.0)

    def drive_to(self, robot, x, y):
        self._record("drive_to", robot, x, y)
        room = self.room_of_point[(robot, x, y)]
        with self.lock:
            self.driven[room] = self.driven.get(room, 0) + 1
        return self.drive_script.get((x, y), Drive("", "arrived", 1.0))

    def coverage(self, room_id):
        values = self.coverage_script.get(room_id, [None])
        return values[min(self.driven.get(room_id, 0), len(values) - 1)]

    def save(self, campaign):
        self._record("save")
        with self.lock:
            self.saves.append(copy.deepcopy(campaign))

    def progress(self, campaign, robot, room, coverage):
        self._record("progress", robot, room.room_id, coverage)

    def scanned(self, robot, room_id):
        self._record("scanned", robot, room_id)

    def return_to_start(self, robot):
        self._record("return_to_start", robot)

    def now(self):
        with self.lock:
            self.clock += dt.timedelta(seconds=1)
            return self.clock

    def elapsed(self):
        return self.elapsed_s(self)

    def cancelled(self):
        return self.cancel_when(self)


def make_campaign(*rooms, robot="", **fields):
    """A running campaign over rooms "A", "B", ... (or (room_id, viewpoints)); the k-th room's
    viewpoints are VIEWPOINTS moved 10 m east k times."""
    turns = []
    for k, r in enumerate(rooms):
        room_id, points = (r, [(x + 10.0 * k, y) for x, y in VIEWPOINTS]) if isinstance(r, str) else r
        turns.append(CampaignRoom(room_id, robot=robot, reason="never scanned", viewpoints=list(points), predicted=0.9))
    return Campaign(id="c1", storey="Niveau 0", coverage_target=0.8, rooms=turns, **fields)


def run(campaign, hooks):
    for room in campaign.rooms:  # which room a viewpoint belongs to (for the coverage script)
        for x, y in room.viewpoints:
            hooks.room_of_point[(room.robot, x, y)] = room.room_id
    return CampaignRunner(campaign, hooks).run()


def test_a_room_is_done_at_the_first_viewpoint_that_reaches_the_target_and_the_rest_are_not_driven():
    c = make_campaign("A")
    hooks = FakeHooks(coverage={"A": [0.1, 0.85]})
    run(c, hooks)
    room = c.room("A")
    assert room.outcome == DONE and c.state == "succeeded"
    assert hooks.called("drive_to") == [("", 1.0, 1.0)]
    assert room.viewpoints_driven == 1
    assert (room.coverage_before, room.coverage_after) == (0.1, 0.85)
    assert room.distance_m == pytest.approx(5.0 + 1.0)  # to the room, then to the first viewpoint
    assert "85%" in room.reason and room.started < room.ended


def test_a_room_already_covered_before_its_turn_is_done_without_driving():
    c = make_campaign("A", "B")
    hooks = FakeHooks(coverage={"A": [0.9], "B": [0.0, 0.5, 0.9]})
    run(c, hooks)
    assert c.room("A").outcome == DONE and "90%" in c.room("A").reason
    assert [args[1] for args in hooks.called("navigate")] == ["B"]
    assert all(hooks.room_of_point[(r, x, y)] == "B" for r, x, y in hooks.called("drive_to"))
    assert c.room("A").distance_m == 0.0


@pytest.mark.parametrize("failure, outcome", [(HAZARD, SKIPPED_HAZARD), (UNREACHABLE, SKIPPED_UNREACHABLE),
                                              (BLOCKED, SKIPPED_CLOSED)])
def test_a_refused_or_failed_navigation_skips_the_room_with_its_reason(failure, outcome):
    text = f"why: {failure}"
    c = make_campaign("A", "B")
    hooks = FakeHooks(coverage={"A": [0.2], "B": [0.1, 0.9]}, navigate={"A": [Drive(failure, text, 2.5)]})
    run(c, hooks)
    a = c.room("A")
    assert (a.outcome, a.reason, a.distance_m) == (outcome, text, 2.5)
    assert a.viewpoints_driven == 0 and not [d for d in hooks.called("drive_to") if hooks.room_of_point[d] == "A"]
    assert c.room("B").outcome == DONE  # the tour goes on
    assert c.state == "succeeded"


def test_a_navigation_interrupted_by_a_follower_restart_is_sent_again():
    c = make_campaign("A")
    restarted = Drive(RESTARTED, FOLLOWER_RESTARTED, 1.0)
    hooks = FakeHooks(coverage={"A": [0.1, 0.9]}, navigate={"A": [restarted] * RETRIES})
    run(c, hooks)
    assert len(hooks.called("navigate")) == RETRIES + 1
    assert c.room("A").outcome == DONE
    assert c.room("A").distance_m == pytest.approx(RETRIES * 1.0 + 5.0 + 1.0)


def test_a_navigation_that_keeps_restarting_is_given_up_after_the_retries():
    c = make_campaign("A")
    hooks = FakeHooks(coverage={"A": [0.1]}, navigate={"A": [Drive(RESTARTED, FOLLOWER_RESTARTED)] * (RETRIES + 5)})
    run(c, hooks)
    assert len(hooks.called("navigate")) == RETRIES + 1
    assert c.room("A").outcome == SKIPPED_UNREACHABLE and c.room("A").reason == FOLLOWER_RESTARTED


def test_a_cancel_during_a_restarted_navigation_sends_no_new_goal():
    c = make_campaign("A", "B")
    cancel = {"now": False}

    class Hooks(FakeHooks):
        def navigate(self, robot, room_id, confirm_hazard):
            super().navigate(robot, room_id, confirm_hazard)
            cancel["now"] = True  # the operator cancels while the follower restarts
            return Drive(RESTARTED, FOLLOWER_RESTARTED)
    hooks = Hooks(coverage={"A": [0.1]}, cancel_when=lambda h: cancel["now"])
    run(c, hooks)
    assert len(hooks.called("navigate")) == 1
    assert [r.outcome for r in c.rooms] == [CANCELLED, CANCELLED] and c.state == "cancelled"


def test_viewpoints_exhausted_leave_the_target_not_reached_with_the_measured_share():
    c = make_campaign("A")
    hooks = FakeHooks(coverage={"A": [0.1, 0.3, 0.5, 0.62]})
    run(c, hooks)
    a = c.room("A")
    assert a.outcome == NOT_REACHED and a.viewpoints_driven == 3
    assert len(hooks.called("drive_to")) == 3
    assert "62% seen < 80% after 3 viewpoint(s)" in a.reason
    assert a.coverage_after == 0.62
    assert c.state == "succeeded"  # every room had its turn


def test_a_viewpoint_the_robot_cannot_reach_is_named_in_the_reason():
    c = make_campaign("A")
    hooks = FakeHooks(coverage={"A": [0.1, 0.4]}, drives={VIEWPOINTS[1]: Drive(UNREACHABLE, "no path: door closed")})
    run(c, hooks)
    a = c.room("A")
    assert a.outcome == NOT_REACHED and a.viewpoints_driven == 3  # the next viewpoints are still tried
    assert "viewpoint 2 (2.0, 1.0): no path: door closed" in a.reason
    assert "40% seen" in a.reason


def test_not_reached_reason_says_what_the_plan_expected():
    room = CampaignRoom("A", viewpoints=VIEWPOINTS, viewpoints_driven=3, predicted=0.6)
    assert "the BIM predicts 60% at most" in not_reached_reason(room, 0.55, 0.8, [])
    room.predicted = 0.95
    assert "furniture or obstacles not in the BIM" in not_reached_reason(room, 0.55, 0.8, [])
    assert "coverage not measured" in not_reached_reason(room, None, 0.8, [])


def test_a_cancel_mid_room_cancels_it_and_every_room_after_it():
    c = make_campaign("A", "B", "C", return_to_start=True)
    # cancelled once the robot stood at the first viewpoint of room B (A took one viewpoint)
    hooks = FakeHooks(coverage={"A": [0.1, 0.9], "B": [0.1, 0.3], "C": [0.1]},
                      cancel_when=lambda h: len(h.called("drive_to")) >= 2)
    run(c, hooks)
    assert [r.outcome for r in c.rooms] == [DONE, CANCELLED, CANCELLED]
    assert "after 1 viewpoint(s)" in c.room("B").reason and "before this room" in c.room("C").reason
    assert c.state == "cancelled" and c.message.startswith("campaign cancelled: 1 of 3 room(s) done")
    assert [a[1] for a in hooks.called("navigate")] == ["A", "B"]
    assert hooks.called("scanned") == [("", "A")]
    assert hooks.called("return_to_start") == []  # a cancelled campaign stops where it is
    assert c.ended is not None and hooks.saves[-1].state == "cancelled"


def test_past_max_duration_the_remaining_rooms_time_out_and_the_campaign_is_aborted():
    c = make_campaign("A", "B", "C", max_duration=25.0)
    hooks = FakeHooks(coverage={"A": [0.1, 0.5, 0.9], "B": [0.1, 0.3], "C": [0.1]},
                      elapsed_s=lambda h: 10.0 * len(h.called("drive_to")))
    run(c, hooks)
    assert [r.outcome for r in c.rooms] == [DONE, TIMED_OUT, TIMED_OUT]
    assert "reached in the room" in c.room("B").reason and "before this room" in c.room("C").reason
    assert c.room("B").viewpoints_driven == 1
    assert c.state == "aborted" and "2 timed out" in c.message
    assert [a[1] for a in hooks.called("navigate")] == ["A", "B"]


def test_a_resumed_room_continues_at_its_next_viewpoint_and_keeps_its_coverage_before():
    c = make_campaign("A", "B")
    a = c.room("A")
    a.outcome, a.viewpoints_driven, a.coverage_before, a.started, a.distance_m = ACTIVE, 1, 0.2, T0, 7.0
    hooks = FakeHooks(coverage={"A": [0.4, 0.9], "B": [0.1, 0.9]})
    run(c, hooks)
    assert a.outcome == DONE and a.coverage_before == 0.2 and a.started == T0
    assert hooks.called("navigate")[0][1] == "A"  # back to the room first
    assert hooks.called("drive_to")[0] == ("", *VIEWPOINTS[1])  # then its second viewpoint
    assert a.viewpoints_driven == 2 and a.distance_m == pytest.approx(7.0 + 5.0 + 1.0)


def test_the_campaign_is_saved_when_each_turn_starts_and_ends():
    c = make_campaign("A", "B", "C")
    hooks = FakeHooks(coverage={"A": [0.1, 0.9], "B": [0.1], "C": [0.95]}, navigate={"B": [Drive(BLOCKED, "door")]})
    run(c, hooks)
    saved = [tuple(r.outcome for r in s.rooms) for s in hooks.saves]
    for i, final in enumerate([DONE, SKIPPED_CLOSED, DONE]):
        before = tuple(r.outcome for r in c.rooms[:i])
        after = (PENDING,) * (2 - i)
        start = saved.index(before + (ACTIVE,) + after)
        assert saved.index(before + (final,) + after) > start
    assert hooks.saves[-1].state == "succeeded" and hooks.saves[-1].ended is not None
    assert all(s.state == "running" for s in hooks.saves[:-1])


def test_scanned_is_called_for_rooms_done_or_not_reached_only():
    c = make_campaign("A", "B", "C", "D")
    hooks = FakeHooks(coverage={"A": [0.1, 0.9], "B": [0.1, 0.2], "C": [0.1], "D": [0.1]},
                      navigate={"C": [Drive(HAZARD, "hazard")], "D": [Drive(UNREACHABLE, "no route")]})
    run(c, hooks)
    assert [r.outcome for r in c.rooms] == [DONE, NOT_REACHED, SKIPPED_HAZARD, SKIPPED_UNREACHABLE]
    assert hooks.called("scanned") == [("", "A"), ("", "B")]


def test_two_robots_tours_both_run_to_their_end():
    ones = make_campaign("A", ("B", [(5.0, 5.0)]), robot="jackal1")
    twos = make_campaign(("C", [(9.0, 9.0), (9.5, 9.0)]), "D", robot="jackal2")
    c = Campaign(id="c2", storey="Niveau 0", robots=["jackal1", "jackal2"], return_to_start=True,
                 rooms=ones.rooms + twos.rooms)
    hooks = FakeHooks(coverage={"A": [0.1, 0.9], "B": [0.1, 0.9], "C": [0.2, 0.5, 0.7], "D": [0.85]})
    run(c, hooks)
    assert [r.outcome for r in c.rooms] == [DONE, DONE, NOT_REACHED, DONE]
    assert {(a[0], a[1]) for a in hooks.called("navigate")} == {("jackal1", "A"), ("jackal1", "B"), ("jackal2", "C")}
    assert {r for r, *_ in hooks.called("drive_to")} == {"jackal1", "jackal2"}
    assert sorted(hooks.called("scanned")) == [("jackal1", "A"), ("jackal1", "B"), ("jackal2", "C"),
                                               ("jackal2", "D")]
    assert sorted(hooks.called("return_to_start")) == [("jackal1",), ("jackal2",)]
    assert c.state == "succeeded" and all(r.outcome in FINISHED for r in c.rooms)


def test_a_failing_hook_in_a_robots_thread_is_not_hidden_behind_a_succeeded_campaign():
    ones = make_campaign("A", robot="jackal1")
    twos = make_campaign("B", robot="jackal2")
    c = Campaign(id="c3", storey="Niveau 0", robots=["jackal1", "jackal2"], rooms=ones.rooms + twos.rooms)

    class Hooks(FakeHooks):
        def navigate(self, robot, room_id, confirm_hazard):
            if robot == "jackal2":
                raise RuntimeError("the navigate_to_room client broke")
            return super().navigate(robot, room_id, confirm_hazard)
    hooks = Hooks(coverage={"A": [0.1, 0.9], "B": [0.1]})
    with pytest.raises(RuntimeError, match="client broke"):
        run(c, hooks)
    assert c.room("A").outcome == DONE  # the other robot's tour ran to its end
    assert c.state == "running"  # not ended: resumed after a restart
    assert all(s.state == "running" for s in hooks.saves)


def test_summary_counts_each_outcome():
    c = make_campaign("A", "B", "C", "D", "E", "F")
    for room, outcome, m in zip(c.rooms, [DONE, DONE, NOT_REACHED, SKIPPED_HAZARD, SKIPPED_CLOSED, TIMED_OUT],
                                [3.0, 4.0, 2.5, 0.0, 1.0, 0.0]):
        room.outcome, room.distance_m = outcome, m
    c.state = "aborted"
    assert summary(c) == ("campaign aborted: 2 of 6 room(s) done, 1 target not reached, 2 skipped, 1 timed out, "
                          "10.5 m driven")
    for room in c.rooms:
        room.outcome = CANCELLED
    c.state = "cancelled"
    assert summary(c) == "campaign cancelled: 0 of 6 room(s) done, 6 cancelled, 10.5 m driven"


def test_a_preempted_navigation_cancels_the_room():
    c = make_campaign("A")
    hooks = FakeHooks(coverage={"A": [0.1]}, navigate={"A": [Drive(PREEMPTED, "preempted")]},
                      cancel_when=lambda h: bool(h.called("navigate")))
    run(c, hooks)
    assert c.room("A").outcome == CANCELLED and c.state == "cancelled"


# -- what the follower's abort messages say (navigation.legs.failure_kind) ---------------------------
def route(success=True, message="", warning=False, hazard_rooms=()):
    return SimpleNamespace(success=success, message=message, warning=warning, hazard_rooms=list(hazard_rooms))


def test_failure_kind_classifies_the_followers_abort_messages():
    hazard = route_refusal(route(warning=True, hazard_rooms=["CORRIDOR SUD 1"]), confirm_hazard=False)
    assert "CORRIDOR SUD 1" in hazard
    assert route_refusal(route(warning=True, hazard_rooms=["CORRIDOR SUD 1"]), confirm_hazard=True) is None
    no_route = route_refusal(route(success=False, message="no route from BUREAU to ATELIER on storey Niveau 0"),
                             confirm_hazard=False)
    assert failure_kind(FOLLOWER_RESTARTED) == RESTARTED
    # a planner server restarting is waited for and the room sent again, not skipped
    assert failure_kind(PLANNER_UNAVAILABLE + "timeout exceeded while waiting for service /birs/plan_semantic_path") \
        == RESTARTED
    assert failure_kind(hazard) == HAZARD
    assert failure_kind("waypoint D12: no path to (3.00, 4.00): the goal is in an obstacle") == BLOCKED
    assert failure_kind(no_route) == UNREACHABLE
    assert failure_kind("the robot at (1.00, 2.00) is in no room; give start_room") == UNREACHABLE
    assert failure_kind("") == UNREACHABLE


def test_a_campaign_the_stack_stopped_during_is_ended_not_driven_again():
    from birs_planner.planning.campaign_run import interrupt
    c = make_campaign("A", "B", "C")
    c.rooms[0].outcome, c.rooms[0].coverage_after = DONE, 0.9
    c.rooms[1].outcome, c.rooms[1].viewpoints_driven = ACTIVE, 1
    interrupt(c, T0, "the stack stopped during it")
    assert [r.outcome for r in c.rooms] == [DONE, CANCELLED, CANCELLED]
    assert c.rooms[0].reason == "never scanned"  # what had ended stays as it was
    assert all(r.reason == "the stack stopped during it" and r.ended == T0 for r in c.rooms[1:])
    assert (c.state, c.ended) == ("aborted", T0)
    assert c.remaining() == []
    assert c.message.startswith("campaign aborted (the stack stopped during it): 1 of 3 room(s) done")
    assert "2 cancelled" in c.message
