"""The waypoint follower's decisions without ROS (birs_planner.navigation: legs, passage_gate,
traffic, planners, drive): a route's legs, the passage gate on approach, the robot in the way,
re-planning on a blocked path, the drive loop on a fake robot."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from birs_planner.grid.gridmap import OCCUPIED, GridMap
from birs_planner.navigation.astar import CostParams, PathError
from birs_planner.common.params import dataclass_from_params
from birs_planner.navigation.drive import Cancelled, Driver, LocalizationGate, NodeParams, Robot
from birs_planner.navigation.follower import FollowerParams, PurePursuit
from birs_planner.navigation.legs import Rooms, RouteHooks, RouteLegs, navigate_to_room, room_goal, route_refusal
from birs_planner.navigation.passage_gate import Passages
from birs_planner.navigation.planners import MergedMaps, Planners
from birs_planner.navigation.traffic import GIVING_WAY, Status, Traffic



class Log:
    """Records what would go to rosout."""

    def __init__(self):
        self.lines = []

    def _record(self, *args):
        args = args[1:] if isinstance(args[0], (int, float)) else args  # the throttle period
        self.lines.append(args[0] % args[1:] if len(args) > 1 else args[0])

    info = warn = info_throttle = warn_throttle = error = _record


def step(id_, x, y, room=False, name=None):
    return SimpleNamespace(id=id_, name=name or id_, kind=1 if room else 0, ROOM=1, position=SimpleNamespace(x=x, y=y))


# -- legs --------------------------------------------------------------------------------------
def test_route_legs_skip_the_start_room_and_end_with_the_goal_tolerance():
    params = FollowerParams()
    steps = [step("R1", 0, 0, room=True), step("D1", 3, 0), step("R2", 3, 4, room=True)]
    legs = RouteLegs(steps, params)
    got = list(legs.legs())
    assert [leg.step.id for leg in got] == ["D1", "R2"]
    assert got[0].tolerance == params.waypoint_tolerance and got[1].tolerance == pytest.approx(3 * params.xy_goal_tolerance)
    assert got[0].tail == pytest.approx(4.0) and got[1].tail == 0.0
    assert legs.remaining_route(0) == [steps[2]]


def test_route_legs_count_rooms_once_and_give_back_the_passage_once_past_it():
    steps = [step("R1", 0, 0, room=True), step("D1", 3, 0), step("R2", 3, 4, room=True)]
    legs = RouteLegs(steps, FollowerParams(passage_release_distance=1.5))
    assert legs.at(1.0, 0.0, "R1", "Office") == (None, None)
    assert legs.current_room == "Office"
    assert legs.leg_done(steps[1]) is None  # a door: remembered to give back
    assert legs.at(3.0, 1.0, "R2", "Lab") == ("R2", None)  # 1 m past the door: kept
    assert legs.at(3.0, 2.0, "R2", "Lab") == (None, steps[1])  # 2 m past: give it back, once
    assert legs.at(3.0, 3.0, "R2", "Lab") == (None, None)
    assert legs.leg_done(steps[2]) is None  # already crossed
    legs.distance = 7.04
    assert legs.crossed == ["R1", "R2"]
    assert legs.summary() == "reached R2: 2 rooms, 7.0 m"
    legs.waited["s"] = 12.4
    assert legs.summary() == "reached R2: 2 rooms, 7.0 m, waited 12 s for passages in use"


def test_a_lone_start_room_is_driven_to():
    legs = RouteLegs([step("R1", 1, 2, room=True)], FollowerParams())
    assert [leg.step.id for leg in legs.legs()] == ["R1"]


def test_route_refusal():
    ok = SimpleNamespace(success=True, message="", warning=False, hazard_rooms=[])
    assert route_refusal(ok, False) is None
    assert route_refusal(SimpleNamespace(success=False, message="no route", warning=False), False) == "no route"
    hazard = SimpleNamespace(success=True, message="", warning=True, hazard_rooms=["R7", "R8"])
    assert route_refusal(hazard, False).startswith("the route crosses high-hazard room(s) R7, R8: resend")
    assert route_refusal(hazard, True) is None


def test_room_goal_moves_off_an_occupied_centre_and_keeps_a_door_centre():
    class Planner:
        def free_point_near(self, xy, radius, accept):
            assert accept(5.0, 5.0) and not accept(0.0, 0.0)
            return (5.0, 5.5)
    room_id_at = lambda x, y: "R2" if x > 1 else None  # noqa: E731
    log = Log()
    assert room_goal(step("R2", 5, 5, room=True), Planner(), 3.0, room_id_at, log) == (5.0, 5.5)
    assert "the centre of R2 (5.00, 5.00) is occupied" in log.lines[0]
    assert room_goal(step("D1", 5, 5), Planner(), 3.0, room_id_at, log) == (5, 5)

    def no_building(x, y):
        raise KeyError("storey")

    class Asks:
        def free_point_near(self, xy, radius, accept):
            return accept(*xy)
    assert room_goal(step("R2", 5, 5, room=True), Asks(), 3.0, no_building, log, (KeyError,)) == (5, 5)


# -- passage gate ------------------------------------------------------------------------------
class Clock:
    """Fake time: sleeping and rate periods advance it."""

    def __init__(self, t=100.0):
        self.t = t

    def now(self):
        return self.t

    def sleep(self, s):
        self.t += s

    def rate(self, hz):
        return SimpleNamespace(sleep=lambda: self.sleep(1.0 / hz))

    def is_shutdown(self):
        return False


def passages(answers, robot="jackal2", **params):
    clock, status, calls = Clock(), Status(), []

    def reserve(link, release=False):
        calls.append((link, release))
        return None if release else answers.pop(0)
    return Passages(robot, FollowerParams(**params), reserve, status, clock.now, Log()), clock, status, calls


def test_the_passage_gate_asks_only_on_approach_and_waits_while_another_robot_holds_it():
    held = SimpleNamespace(granted=False, narrow=True, holder="jackal1")
    free = SimpleNamespace(granted=True, narrow=True, holder="")
    p, clock, status, calls = passages([held, free], passage_approach_distance=3.0)
    waited = {"s": 0.0}
    gate = p.gate(step("D1", 10, 0), waited)
    assert gate(5.0, 0.0) and calls == []  # 5 m away: not asked yet
    assert not gate(8.0, 0.0) and gate.holder == "jackal1"
    assert status["state"] == "waiting" and status["detail"] == "waiting for D1 (held by jackal1)"
    clock.sleep(0.2)
    assert not gate(8.0, 0.0) and len(calls) == 1  # asked again only every 0.5 s
    clock.sleep(0.5)
    assert gate(8.0, 0.0)
    assert status["holding"] == "D1" and status["state"] == "driving" and status["detail"] == ""
    assert waited["s"] == pytest.approx(0.7)
    assert gate(9.0, 0.0) and len(calls) == 2  # granted: not asked again
    p.release()
    assert calls[-1] == ("D1", True) and status["holding"] == ""


def test_the_passage_gate_gives_up_after_the_wait_timeout_and_never_stops_a_lone_robot():
    held = SimpleNamespace(granted=False, narrow=True, holder="jackal1")
    p, clock, _status, _calls = passages([held] * 10, passage_wait_timeout=2.0)
    gate = p.gate(step("D1", 0, 0), {"s": 0.0})
    assert not gate(0.0, 0.0)
    clock.sleep(2.5)
    with pytest.raises(PathError, match="waited 2 s for D1, held by another robot"):
        gate(0.0, 0.0)
    lone, _clock, _status, calls = passages([])
    lone.robot = ""
    assert lone.gate(step("D1", 0, 0), {"s": 0.0})(0.0, 0.0) and calls == []


def test_asking_for_a_passage_gives_back_the_one_held():
    p, _clock, status, calls = passages([None])  # the planner server is unreachable: drive on
    status.set(holding="D0")
    assert p.gate(step("D1", 0, 0), {"s": 0.0})(0.0, 0.0)
    assert calls == [("D0", True), ("D1", False)] and status["holding"] == ""


# -- traffic -----------------------------------------------------------------------------------
def straight_follower(x0=0.0, x1=5.0):
    return PurePursuit(np.column_stack([np.arange(x0, x1, 0.05), np.zeros(int(round((x1 - x0) / 0.05)))]),
                       FollowerParams())


def test_a_robot_on_the_path_ahead_is_in_the_way_and_one_behind_is_not():
    traffic = Traffic("jackal1", FollowerParams(robot_clearance=0.6, robot_lookahead=1.5), 0.56)
    follower = straight_follower()
    assert traffic.update("jackal2", (1.0, 0.2), "driving", "")
    assert not traffic.update("jackal1", (1.0, 0.2), "driving", "")  # itself
    assert not traffic.update("jackal3", (math.nan, 0.0), "driving", "")
    assert traffic.robot_in_the_way(follower, (0.0, 0.0, 0.0), 0.05) == "jackal2"
    traffic.update("jackal2", (3.0, 0.0), "driving", "")  # beyond robot_lookahead
    assert traffic.robot_in_the_way(follower, (0.0, 0.0, 0.0), 0.05) is None
    traffic.update("jackal2", (-0.3, 0.0), "driving", "")  # behind
    assert traffic.robot_in_the_way(follower, (0.0, 0.0, 0.0), 0.05) is None
    traffic.keep_only(set())
    assert traffic.others == {}


def test_the_robot_made_way_for_stops_the_drive_aside_only_where_the_two_would_touch():
    traffic = Traffic("jackal2", FollowerParams(), 0.56)
    traffic.update("jackal1", (0.0, -0.5), "driving", "")  # 0.5 m away, beside the start
    away = PurePursuit(np.array([[0.0, 0.0], [0.0, 0.5], [0.0, 1.0]]), FollowerParams())
    towards = PurePursuit(np.array([[0.0, 0.0], [0.3, -0.3], [0.6, -0.6]]), FollowerParams())
    assert traffic.robot_in_the_way(away, (0.0, 0.0, math.pi / 2), 0.05, close_to="jackal1") is None
    assert traffic.robot_in_the_way(towards, (0.0, 0.0, -math.pi / 4), 0.05, close_to="jackal1") == "jackal1"


def test_in_the_way_of_giving_way_and_passed():
    traffic = Traffic("jackal2", FollowerParams(robot_clearance=0.6, robot_yield_timeout=20.0), 0.56)
    traffic.update("jackal1", (0.0, 0.0), "driving", f"{GIVING_WAY}jackal2")
    traffic.set_plan("jackal1", [(x, 0.0) for x in np.arange(0.0, 6.0, 0.1)])
    assert traffic.in_the_way_of("jackal1", (4.0, 0.1)) and not traffic.in_the_way_of("jackal1", (4.0, 2.0))
    assert traffic.giving_way("jackal1")
    assert not traffic.other_gives_way("jackal1", 5.0)  # jackal2 is the later name: its turn
    first = Traffic("jackal1", FollowerParams(robot_yield_timeout=20.0), 0.56)
    first.update("jackal2", (4.0, 0.0), "driving", "")
    assert first.other_gives_way("jackal2", 5.0) and not first.other_gives_way("jackal2", 30.0)
    first.update("jackal2", (4.0, 0.0), "driving", f"{GIVING_WAY}jackal1")
    assert first.other_gives_way("jackal2", 30.0)  # it does already: wait for it
    mine = np.array([(x, 0.0) for x in np.arange(6.0, 0.0, -0.1)])
    assert not traffic.has_passed("jackal1", mine, (4.0, 0.0))
    traffic.update("jackal1", (0.0, 0.0), "idle", "")
    assert traffic.has_passed("jackal1", mine, (4.0, 0.0)) and not traffic.in_the_way_of("jackal1", (4.0, 0.1))


# -- planners and the drive loop ---------------------------------------------------------------
def planners():
    """Planners on a 4 m x 2 m corridor (0.05 m cells) walled top and bottom."""
    occ = np.zeros((40, 80), dtype=np.int8)
    occ[0, :] = occ[-1, :] = OCCUPIED
    grid = GridMap(occ, 0.05, (0.0, 0.0))
    p = Planners(CostParams(), Log())
    p.use_semantic(grid)
    return p


def test_a_new_obstacle_on_the_path_ahead_blocks_it():
    p = planners()
    follower = PurePursuit(p.plan_path((0.5, 1.0), (3.5, 1.0), 0.1, Clock(), 1.0).points, FollowerParams())
    assert not p.path_blocked(follower)
    merged = p.semantic.copy()
    merged.occupancy[:, 40:42] = OCCUPIED  # a wall across the corridor at x = 2 m
    p.fold_merged(merged)
    assert p.path_blocked(follower)
    # scans close every way: the BIM map still has one (the robot re-plans on the merged map as it goes)
    assert p.plan_path((0.5, 1.0), (3.5, 1.0), 0.1, Clock(), 1.0).length > 2.9
    assert "on the merged map; planning on the BIM map" in p.log.lines[-1]
    p.use_semantic(merged)
    with pytest.raises(PathError, match="unreachable"):
        p.plan_path((0.5, 1.0), (3.5, 1.0), 0.1, Clock(), 1.0)


class FakeRobot:
    """A kinematic robot: each rate period it moves by the last command."""

    def __init__(self, x=0.5, y=1.0, yaw=0.0, cancel_after=None):
        self.pose_xy = [x, y, yaw]
        self.commands = []
        self.clock = Clock()
        self.cancel_after = cancel_after
        self.paths = []

    def pose(self, timeout=0.5):
        return tuple(self.pose_xy)

    def send(self, v, w):
        self.commands.append((v, w))

    def step(self):
        dt = 0.1
        v, w = self.commands[-1] if self.commands else (0.0, 0.0)
        x, y, yaw = self.pose_xy
        self.pose_xy = [x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw + w * dt]
        self.clock.sleep(dt)

    def cancelled(self):
        return self.cancel_after is not None and len(self.commands) >= self.cancel_after

    def driver(self, p, traffic=None, params=FollowerParams()):
        robot = Robot(self.pose, self.send, SimpleNamespace(now=self.clock.now, sleep=self.clock.sleep,
                                                            rate=lambda hz: SimpleNamespace(sleep=self.step),
                                                            is_shutdown=lambda: False),
                      Log(), publish_path=self.paths.append)
        return Driver(robot, params, 10.0, p, traffic or Traffic("", params, 0.56), Status(), 1.0, 0.34, 0.215)


def test_drive_to_reaches_the_goal_and_stops():
    fake = FakeRobot()
    travelled = fake.driver(planners()).drive_to((3.0, 1.0), None, 0.15, fake.cancelled)
    assert math.hypot(fake.pose_xy[0] - 3.0, fake.pose_xy[1] - 1.0) < 0.2
    assert 2.0 < travelled < 3.0
    assert fake.commands[-1] == (0.0, 0.0) and max(v for v, _ in fake.commands) > 0.5
    assert len(fake.paths) == 1


def test_drive_to_stops_when_cancelled():
    fake = FakeRobot(cancel_after=5)
    with pytest.raises(Cancelled):
        fake.driver(planners()).drive_to((3.0, 1.0), None, 0.15, fake.cancelled)
    assert len(fake.commands) == 6 and fake.commands[-1] == (0.0, 0.0)


def test_drive_to_holds_still_for_a_robot_in_the_way_and_a_shut_gate():
    fake = FakeRobot(cancel_after=30)
    params = FollowerParams(robot_wait_replan=100.0)
    traffic = Traffic("jackal1", params, 0.56)
    traffic.update("jackal2", (1.2, 1.0), "driving", "")
    with pytest.raises(Cancelled):
        fake.driver(planners(), traffic, params).drive_to((3.0, 1.0), None, 0.15, fake.cancelled)
    assert set(fake.commands) == {(0.0, 0.0)} and fake.pose_xy[0] == 0.5

    fake = FakeRobot(cancel_after=30)
    shut = lambda x, y: False  # noqa: E731
    shut.holder = ""
    with pytest.raises(Cancelled):
        fake.driver(planners()).drive_to((3.0, 1.0), None, 0.15, fake.cancelled, gate=shut)
    assert set(fake.commands) == {(0.0, 0.0)}


def test_the_localization_gate_stops_the_robot_and_asks_for_updates_in_place():
    clock, asked = Clock(), []
    gate = LocalizationGate(FollowerParams(), clock.now, lambda: asked.append(clock.now()))
    assert gate() == (1.0, "")  # no localizer reports: full speed
    gate.updated(0.5)
    share, why = gate()
    assert share == 0.0 and why.startswith("the localization is uncertain") and len(asked) == 1
    gate()
    assert len(asked) == 1  # at most every 0.5 s
    clock.sleep(0.5)
    gate()
    assert len(asked) == 2
    gate.updated(0.2)
    assert 0.3 < gate()[0] < 1.0


# -- a whole route (RouteLegs.drive, navigate_to_room) -------------------------------------------
class FakeDriver:
    """drive_to along straight lines: reports the legs' feedback at the goal, or fails/cancels on a leg."""

    def __init__(self, fail_at=None, cancel_at=None):
        self.goals, self.fail_at, self.cancel_at = [], fail_at, cancel_at

    def drive_to(self, goal, goal_yaw, tolerance, cancelled, feedback=None, gate=None):
        self.goals.append((goal, tolerance, gate is not None))
        if len(self.goals) == self.cancel_at:
            raise Cancelled()
        if len(self.goals) == self.fail_at:
            raise PathError("no path")
        feedback(goal[0], goal[1], 0.0, 0.0)
        return 2.0


def route_hooks(rooms, plan=None, pose=(0.0, 0.0, 0.0)):
    calls = {"marked": [], "feedback": [], "released": 0}
    status = Status()

    class FakePassages:
        def gate(self, step, waited):
            waited["s"] += 3.0  # as if it had waited for another robot
            return lambda x, y: True

        def release(self):
            calls["released"] += 1
            status.set(holding="")

    def room_at(x, y):
        return next(((r, r.lower()) for r, (x0, x1) in rooms.items() if x0 <= x < x1), (None, ""))
    hooks = RouteHooks(pose=lambda timeout: pose, plan=plan, room_goal=lambda s: (s.position.x, s.position.y),
                       room_at=room_at, mark_room=calls["marked"].append, passages=FakePassages(), status=status,
                       feedback=lambda legs, leg, m: calls["feedback"].append((leg.step.id, m)),
                       pose_errors=LookupError, service_errors=OSError)
    return hooks, calls, status


ROOMS = {"R1": (-1.0, 2.0), "R2": (2.0, 9.0)}
STEPS = [step("R1", 0, 0, room=True), step("D1", 2.5, 0), step("R2", 6, 0, room=True)]


def test_driving_a_route_marks_rooms_reports_feedback_and_ends_with_a_summary():
    hooks, calls, status = route_hooks(ROOMS)
    legs, driver = RouteLegs(STEPS, FollowerParams(passage_release_distance=1.5)), FakeDriver()
    status.set(holding="D1")
    assert legs.drive(driver, lambda: False, hooks) == ("succeeded", "reached R2: 2 rooms, 4.0 m, waited 3 s for passages in use")
    assert [(g, gated) for g, _, gated in driver.goals] == [((2.5, 0), True), ((6, 0), False)]
    assert calls["marked"] == ["R1", "R2"]  # the start room, then R2 once (crossed, not again on arrival)
    assert calls["feedback"] == [("D1", 3.5), ("R2", 0.0)]
    assert calls["released"] == 1 and status["holding"] == ""  # 3.5 m past the door
    assert status["route"] == [] and legs.waited_s == 3.0
    assert legs.feedback_fields(next(legs.legs()), 3.5) == dict(
        waypoint_count=2, current_room="r2", next_waypoint="D1", waypoint_index=0, distance_remaining_m=3.5)


def test_a_route_that_fails_or_is_cancelled_says_where():
    hooks, _calls, _status = route_hooks(ROOMS)
    legs = RouteLegs(STEPS, FollowerParams())
    assert legs.drive(FakeDriver(fail_at=2), lambda: False, hooks) == ("aborted", "waypoint R2: no path")
    assert legs.distance == 2.0 and legs.crossed == ["R1", "R2"]  # the door stands in R2
    assert RouteLegs(STEPS, FollowerParams()).drive(FakeDriver(cancel_at=1), lambda: False, hooks) == (
        "preempted", "preempted")


def lift_step(id_, x, y, storey):
    return SimpleNamespace(id=id_, name=id_, kind=3, ROOM=1, LIFT=3, position=SimpleNamespace(x=x, y=y), storey=storey)


def test_a_lift_step_drives_into_the_car_rides_and_goes_on_on_the_new_storey():
    """Issue 37: the leg to the lift's spot at the final-goal tolerance, the ride from the storey the
    route was on, then the legs on the storey it arrives on."""
    hooks, calls, _status = route_hooks({"R1": (-1.0, 2.0), "L0": (2.0, 4.0), "U1": (4.0, 9.0)})
    rides = []
    hooks.ride_lift = lambda s, frm, cancelled: rides.append((s.id, frm, s.storey)) or ""
    steps = [step("R1", 0, 0, room=True), step("D1", 1.5, 0), step("L0", 3, 0, room=True),
             lift_step("lift1", 3.0, 0.5, "Niveau 1"), step("U1", 6, 0, room=True)]
    for s, storey in zip(steps, ["Niveau 0", "Niveau 0", "Niveau 0", "Niveau 1", "Niveau 1"]):
        s.storey = storey
    params = FollowerParams()
    legs, driver = RouteLegs(steps, params), FakeDriver()
    assert legs.drive(driver, lambda: False, hooks)[0] == "succeeded"
    assert [(g, tol) for g, tol, _ in driver.goals][2] == ((3.0, 0.5), params.xy_goal_tolerance)
    assert not driver.goals[2][2]  # a lift is no narrow passage to reserve
    assert rides == [("lift1", "Niveau 0", "Niveau 1")]
    assert "lift1" not in legs.crossed and legs.crossed[-1] == "U1"
    # a ride that fails ends the route there, saying why; so does a follower without a lift interface
    hooks.ride_lift = lambda s, frm, cancelled: "the car did not come"
    assert RouteLegs(steps, params).drive(FakeDriver(), lambda: False, hooks) == (
        "aborted", "lift lift1 to Niveau 1: the car did not come")
    hooks.ride_lift = None
    assert RouteLegs(steps, params).drive(FakeDriver(), lambda: False, hooks)[1].endswith("no lift interface")


def route(success=True, warning=False):
    return SimpleNamespace(success=success, message="ok" if success else "no route", warning=warning,
                           hazard_rooms=["Lab"], total_weight=7.5, avoided_busy=["D9"], semantic_path=STEPS)


def nav_goal(room="R2", start_room="", confirm_hazard=False):
    return SimpleNamespace(room=room, start_room=start_room, confirm_hazard=confirm_hazard, share_room=False)


def test_navigate_to_room_starts_in_the_robots_room_and_fills_the_result():
    requests = []
    hooks, _calls, status = route_hooks(ROOMS, plan=lambda **r: requests.append(r) or route())
    result = SimpleNamespace()
    assert navigate_to_room(nav_goal(), result, hooks, FakeDriver(), lambda: False, FollowerParams(), "jackal1") == "succeeded"
    assert requests == [dict(start="R1", goal="R2", now="", robot="jackal1", start_mission=True, share_room=False)]
    assert result.success and result.message.startswith("reached R2: 2 rooms, 4.0 m")
    assert (result.total_weight, result.avoided_busy, result.rooms_crossed, result.distance_m, result.waited_s) == (
        7.5, ["D9"], ["R1", "R2"], 4.0, 3.0)
    assert status["state"] == "driving" and status["goal_room"] == "R2" and status["detail"] == "ok"


def test_navigate_to_room_refuses_without_a_start_room_a_planner_or_a_confirmed_hazard():
    def aborted(goal, hooks):
        result = SimpleNamespace()
        assert navigate_to_room(goal, result, hooks, FakeDriver(), lambda: False, FollowerParams()) == "aborted"
        assert not result.success and not hasattr(result, "distance_m")
        return result.message
    assert aborted(nav_goal(), route_hooks(ROOMS, pose=(20.0, 1.0, 0.0))[0]) == (
        "the robot at (20.00, 1.00) is in no room; give start_room")

    def unreachable(**_request):
        raise OSError("down")
    assert aborted(nav_goal(start_room="R1"), route_hooks(ROOMS, plan=unreachable)[0]) == "planner server unavailable: down"
    hooks = route_hooks(ROOMS)[0]
    hooks.pose = lambda timeout: (_ for _ in ()).throw(LookupError("no tf"))
    assert aborted(nav_goal(), hooks) == "no robot pose: no tf"
    assert aborted(nav_goal(), route_hooks(ROOMS, plan=lambda **r: route(success=False))[0]) == "no route"
    assert "confirm_hazard=true" in aborted(nav_goal(), route_hooks(ROOMS, plan=lambda **r: route(warning=True))[0])


def test_rooms_fetch_the_building_once():
    fetched = []
    building = SimpleNamespace(room_at=lambda x, y, storey: SimpleNamespace(id="R1", label="Office") if x < 1 else None)
    rooms = Rooms(lambda: fetched.append(1) or (building, "S1"))
    assert rooms.room_at(0.5, 0.0) == ("R1", "Office") and rooms.room_id_at(2.0, 0.0) is None
    assert rooms.room_at(3.0, 0.0) == (None, "") and fetched == [1]


# -- the node's plumbing moved here ----------------------------------------------------------------
def test_node_params_read_like_the_node_did():
    given = {"use_merged_map": 0, "astar_landmarks": -3.0, "controller_frequency": "5", "localization_status_topic": ""}
    p = dataclass_from_params(NodeParams, lambda name, default: given.get(name, default))
    assert p.use_merged_map is False and p.astar_landmarks == 0 and p.controller_frequency == 5.0
    assert p.localization_status_topic == "" and p.global_frame == "map" and p.footprint_width == 0.43
    assert NodeParams().nomotion_update_service == "request_nomotion_update" and NodeParams().merged_map_period == 3.0


def test_merged_maps_fold_at_most_every_period_and_skip_bad_maps():
    p, clock, log, folded = planners(), Clock(t=1.0), Log(), []
    clock.is_shutdown = lambda: bool(folded)
    p.fold_merged = folded.append

    def to_gridmap(msg):
        if msg == "bad":
            raise ValueError("shape")
        return msg
    merged = MergedMaps(p, 3.0, to_gridmap, clock, log)
    merged.on_map("bad")
    merged.refresh()
    assert folded == [] and log.lines == ["waypoint_follower: ignoring bad /merged_map: shape"]
    merged.last_rebuild = clock.t  # just rebuilt
    merged.on_map("m1")
    merged.run()  # waits out the period since that rebuild, then folds the latest map
    assert folded == ["m1"] and clock.t == pytest.approx(4.0) and merged.last_rebuild == pytest.approx(4.0)
    assert merged.pending is None and not merged.arrived.is_set()


def test_merged_maps_wait_for_the_bim_map_and_survive_a_failing_fold():
    p, clock, log = Planners(CostParams(), Log()), Clock(), Log()
    merged = MergedMaps(p, 3.0, lambda m: m, clock, log)
    merged.on_map("m1")
    merged.refresh()  # no BIM map yet: kept for later
    assert merged.pending == "m1"
    p.semantic = "grid"
    p.fold_merged = lambda m: (_ for _ in ()).throw(RuntimeError("boom"))
    clock.is_shutdown = lambda: bool(log.lines)
    merged.run()
    assert log.lines == ["waypoint_follower: costmap update failed: boom"]


def test_take_semantic_plans_on_a_good_map_and_logs_a_bad_one():
    p = Planners(CostParams(), Log())
    p.take_semantic("msg", lambda msg: (_ for _ in ()).throw(ValueError("no cells")))
    assert p.current() is None and p.log.lines == ["waypoint_follower: bad /semantic_map: no cells"]
    grid = GridMap(np.zeros((20, 30), dtype=np.int8), 0.05, (0.0, 0.0))
    p.take_semantic("msg", lambda msg: grid)
    assert p.current() is not None and p.log.lines[-1] == "waypoint_follower: costmap 30 x 20 ready"


def test_traffic_follows_each_fleet_robots_plan_once_and_forgets_dropped_robots():
    traffic, followed = Traffic("jackal1", FollowerParams(), 0.56), []

    def status(name, x=1.0):
        return SimpleNamespace(robot=name, pose=SimpleNamespace(x=x, y=0.0), state="driving", detail="")
    traffic.on_status(status("jackal2"), followed.append)
    traffic.on_status(status("jackal2", 2.0), followed.append)
    traffic.on_status(status("jackal1"), followed.append)  # itself
    traffic.on_status(status("jackal3", math.nan), followed.append)  # no pose: ignored
    assert followed == ["jackal2"] and traffic.others == {"jackal2": (2.0, 0.0)}
    traffic.on_fleet([status("jackal4")], followed.append)
    assert followed == ["jackal2", "jackal4"] and set(traffic.others) == {"jackal4"}


def test_status_message_fields_split_the_route():
    status = Status()
    status.set("driving", goal_room="R2", route=STEPS[1:], holding="D1")
    assert status.message_fields("jackal1") == dict(robot="jackal1", state="driving", detail="", goal_room="R2",
                                                    holding="D1", route_links=["D1"], route_rooms=["R2"])


def test_a_goal_that_ends_gives_back_its_passages_and_goes_idle():
    p, _clock, status, calls = passages([])
    published = []
    status.set("driving", goal_room="R2", holding="D1")
    p.goal_ended(lambda: published.append(dict(status)))
    assert calls == [("", True)] and published[0]["state"] == "idle" and published[0]["holding"] == ""
    lone, _clock, _status, lone_calls = passages([], robot="")
    lone.goal_ended(lambda: published.append("lone"))
    assert lone_calls == [] and published[-1] != "lone"


def test_drive_goal_says_how_the_goal_ended():
    fake = FakeRobot()
    assert fake.driver(planners()).drive_goal((3.0, 1.0), None, 0.15, fake.cancelled) == ("succeeded", "goal reached")
    fake = FakeRobot(cancel_after=2)
    assert fake.driver(planners()).drive_goal((3.0, 1.0), None, 0.15, fake.cancelled) == ("preempted", "preempted")
    outcome, why = FakeRobot().driver(planners()).drive_goal((3.0, 5.0), None, 0.15, lambda: False)
    assert outcome == "aborted" and why


def test_the_localization_gate_takes_only_updates_from_a_status():
    gate = LocalizationGate(FollowerParams(), Clock().now, lambda: None)
    gate.on_status(SimpleNamespace(updated=False, position_std=1.0))
    assert not gate.reports
    gate.on_status(SimpleNamespace(updated=True, position_std=1.0))
    assert gate.reports and gate()[0] == 0.0
