"""The legs of a semantic route (navigate_to_room): the route's steps (doors, passages, rooms;
birs_msgs/SemanticStep-like: id, name, kind, ROOM, position.x/y) become drive_to goals, with the
tolerance of each leg, the distance left after it, the rooms crossed on the way and the narrow
passage to give back once far enough past it. A lift step (kind LIFT, issue 37) is a leg to the
lift's spot, then the ride (``RouteHooks.ride_lift``): the legs after it are on the storey it
arrives on.

No ROS: :meth:`RouteLegs.drive` drives each leg (drive.Driver) through the hooks the waypoint
follower gives it (:class:`RouteHooks`), which turns what this says into its messages.
"""
from dataclasses import dataclass
import math
from typing import Any, Callable

from birs_planner.navigation.astar import PathError
from birs_planner.navigation.drive import Cancelled
from birs_planner.planning.campaign_run import BLOCKED, HAZARD, RESTARTED, UNREACHABLE


class Rooms:
    """The rooms of the active storey, from the building model fetched on first use
    (``fetch()``: (Building, active storey), e.g. from /birs/get_building); ``storey`` (set when
    the stack changes storey) wins over the one fetched."""

    def __init__(self, fetch):
        self.fetch = fetch
        self.building_and_storey = None
        self.storey = None

    def room_at(self, x, y):
        """(id, label) of the room of the active storey the point is in, else (None, "")."""
        if self.building_and_storey is None:
            self.building_and_storey = self.fetch()
        building, storey = self.building_and_storey
        room = building.room_at(x, y, self.storey or storey)
        return (room.id, room.label) if room is not None else (None, "")

    def room_id_at(self, x, y):
        return self.room_at(x, y)[0]


#: How a follower that restarted ends the goal it had (birs_planner.ros.action.ServerGroup).
FOLLOWER_RESTARTED = "the waypoint follower restarted during this goal: the robot stopped; send the goal again"
HAZARD_REFUSAL = "the route crosses high-hazard room(s) "
#: A leg whose grid path failed (PathError): the way is blocked (a closed door, an obstacle).
BLOCKED_LEG = "waypoint "
#: The route could not be asked for: the planner server is down or restarting.
PLANNER_UNAVAILABLE = "planner server unavailable: "
#: A lift ride that failed (no car, the robot not in it, the storey switch refused).
LIFT_FAILED = "lift "
#: birs_msgs/SemanticStep.LIFT, for steps that do not carry the constant
LIFT_KIND = 3


def is_lift(step):
    return step.kind == getattr(step, "LIFT", LIFT_KIND)


def route_refusal(route, confirm_hazard):
    """Why a planned route (PlanSemanticPath response: success, message, warning, hazard_rooms)
    is not driven, or None."""
    if not route.success:
        return route.message
    if route.warning and not confirm_hazard:
        return (HAZARD_REFUSAL + ", ".join(route.hazard_rooms)
                + ": resend the goal with confirm_hazard=true to drive it")
    return None


def failure_kind(text):
    """What an aborted navigate_to_room's message says happened (planning.campaign_run's kinds)."""
    if text.startswith(FOLLOWER_RESTARTED) or text.startswith(PLANNER_UNAVAILABLE):
        return RESTARTED
    if text.startswith(HAZARD_REFUSAL):
        return HAZARD
    if text.startswith(BLOCKED_LEG):
        return BLOCKED
    return UNREACHABLE


def room_goal(step, planner, radius, room_id_at, log, lookup_errors=()):
    """Where to drive for a semantic step: a door's centre; a room's centre, or when furniture
    stands there the nearest free point of that room (within ``radius``: ~room_goal_search_radius).
    ``room_id_at(x, y)``: the id of the room a point is in (raising one of ``lookup_errors``
    without a building model: then the centre)."""
    xy = (step.position.x, step.position.y)
    if step.kind != step.ROOM or planner is None:
        return xy
    try:
        found = planner.free_point_near(xy, radius, lambda x, y: room_id_at(x, y) == step.id)
    except lookup_errors:  # no building model: the centre
        return xy
    if found is not None and found != xy:
        log.info("waypoint_follower: the centre of %s (%.2f, %.2f) is occupied; driving to (%.2f, %.2f)",
                 step.name, xy[0], xy[1], found[0], found[1])
    return found or xy


def navigate_to_room(goal, result, hooks, driver, cancelled, params, robot=""):
    """Run one navigate_to_room ``goal`` (NavigateToRoomGoal-like: room, start_room, confirm_hazard,
    share_room): the route from the start room (``goal.start_room``, else the room the robot is
    in) planned with ``hooks.plan``, then driven leg by leg (:meth:`RouteLegs.drive`). Fills
    ``result`` (NavigateToRoomResult-like; not duration_s) and returns the outcome: "succeeded",
    "preempted" or "aborted" (result.message says why)."""
    def abort(text):
        result.success, result.message = False, text
        return "aborted"
    try:
        x, y, _ = hooks.pose(timeout=2.0)
        start = goal.start_room
        if not start:
            start = hooks.room_at(x, y)[0]
            if start is None:
                return abort(f"the robot at ({x:.2f}, {y:.2f}) is in no room; give start_room")
        # a goal that then aborts (hazard not confirmed) ends with an idle status, which the
        # planner server takes as the end of this active route
        route = hooks.plan(start=start, goal=goal.room, now="", robot=robot, start_mission=bool(robot),
                           share_room=goal.share_room)
    except hooks.pose_errors as exc:
        return abort(f"no robot pose: {exc}")
    except hooks.service_errors as exc:
        return abort(f"{PLANNER_UNAVAILABLE}{exc}")
    refusal = route_refusal(route, goal.confirm_hazard)
    if refusal is not None:
        return abort(refusal)
    result.total_weight = route.total_weight
    result.avoided_busy = list(route.avoided_busy)
    steps = list(route.semantic_path)
    hooks.status.set("driving", detail=route.message, goal_room=steps[-1].id, route=steps[1:])
    legs = RouteLegs(steps, params)
    outcome, text = legs.drive(driver, cancelled, hooks)
    result.rooms_crossed, result.distance_m, result.waited_s = legs.crossed, legs.distance, legs.waited_s
    result.success, result.message = outcome == "succeeded", text
    return outcome


@dataclass
class RouteHooks:
    """What driving a route does outside the drive loop (the node's services and messages)."""
    pose: Callable  #: pose(timeout=s) -> (x, y, yaw), raising one of pose_errors
    plan: Callable  #: plan(start=, goal=, now=, robot=, start_mission=, share_room=): PlanSemanticPath
    room_goal: Callable  #: room_goal(step) -> (x, y) to drive to
    room_at: Callable  #: room_at(x, y) -> (room id or None, room name or "")
    mark_room: Callable  #: mark_room(room id): visited (/birs/mark_visited)
    passages: Any  #: passage_gate.Passages: the gate before a narrow passage, and giving it back
    status: Any  #: traffic.Status: what the robot tells the planner server
    feedback: Callable  #: feedback(legs, leg, m left to the route's end), while driving
    pose_errors: Any = ()  #: no robot pose (tf)
    service_errors: Any = ()  #: the planner server unreachable
    #: ride_lift(step, from_storey, cancelled) -> "" once out on step.storey, else why not (raises
    #: drive.Cancelled when cancelled); None: no lifts (a route with one aborts)
    ride_lift: Callable = None


@dataclass
class Leg:
    index: int  #: of the leg among the route's legs
    step: Any  #: the step it drives to
    tolerance: float  #: m, goal tolerance of drive_to
    tail: float  #: m from this leg's step to the route's end, along the steps


class RouteLegs:
    """One run of a semantic route: its legs and what was crossed on the way."""

    def __init__(self, steps, params, release_distance=None):
        self.steps = list(steps)
        self.params = params  # FollowerParams
        self.release_distance = params.passage_release_distance if release_distance is None else release_distance
        # the robot is already in the start room: head for the first door, not the room centre
        self.targets = [s for i, s in enumerate(self.steps) if i > 0] or [self.steps[0]]
        self.crossed = [self.steps[0].id]  # room ids, in order
        self.current_room = self.steps[0].name
        self.passed_link = None  # the narrow passage last driven through, until far enough past it
        self.waited = {"s": 0.0}  # s waited for passages in use (passage_gate)
        self.waited_s = 0.0  # ... as of the last leg driven to its end
        self.distance = 0.0

    def legs(self):
        for k, step in enumerate(self.targets):
            last = k == len(self.targets) - 1
            tolerance = self.params.xy_goal_tolerance * 3 if last else self.params.waypoint_tolerance
            if is_lift(step):  # into the car, not near it
                tolerance = self.params.xy_goal_tolerance
            rest = [(s.position.x, s.position.y) for s in self.targets[k:]]
            tail = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(rest, rest[1:]))
            yield Leg(k, step, tolerance, tail)

    def remaining_route(self, k):
        """The steps after leg ``k``."""
        return self.targets[k + 1:]

    def at(self, x, y, room_id, room_name):
        """The robot is at (x, y), in room ``room_id`` (``room_name``; None, "": in none). Returns
        (room newly crossed or None, the passage last driven through once far enough behind to
        give back, else None)."""
        new_room = None
        if room_id is not None and room_id not in self.crossed:
            self.crossed.append(room_id)
            new_room = room_id
        if room_name:
            self.current_room = room_name
        link = self.passed_link
        if link is not None and math.hypot(x - link.position.x, y - link.position.y) > self.release_distance:
            self.passed_link = None
            return new_room, link
        return new_room, None

    def storey_before(self, step):
        """The storey the route is on when it reaches ``step`` (a lift: the one it leaves)."""
        k = self.steps.index(step)
        return next((s.storey for s in reversed(self.steps[:k]) if getattr(s, "storey", "")), "")

    def leg_done(self, step):
        """``step`` reached; returns its room id when it is a room not crossed before, else None."""
        if is_lift(step):
            return None
        if step.kind != step.ROOM:
            self.passed_link = step
            return None
        if step.id not in self.crossed:
            self.crossed.append(step.id)
            return step.id
        return None

    def drive(self, driver, cancelled, hooks):
        """Drive the legs in turn with ``driver`` (drive.Driver) until the route's end or
        ``cancelled()``, marking the rooms crossed and giving back each narrow passage once far
        enough past it. Returns (outcome, text): ("succeeded", :meth:`summary`), ("preempted",
        "preempted") or ("aborted", why)."""
        hooks.mark_room(self.steps[0].id)
        for leg in self.legs():
            step = leg.step

            def feedback(px, py, _pyaw, remaining, leg=leg):
                new_room, passed = self.at(px, py, *hooks.room_at(px, py))
                if new_room is not None:
                    hooks.mark_room(new_room)
                if passed is not None and hooks.status["holding"] == passed.id:
                    hooks.passages.release()
                hooks.feedback(self, leg, remaining + leg.tail)
            try:
                gate = hooks.passages.gate(step, self.waited) if step.kind != step.ROOM and not is_lift(step) else None
                self.distance += driver.drive_to(hooks.room_goal(step), None, leg.tolerance, cancelled, feedback,
                                                 gate)
                self.waited_s = self.waited["s"]
                if is_lift(step):
                    why = (hooks.ride_lift(step, self.storey_before(step), cancelled) if hooks.ride_lift
                           else "this follower has no lift interface")
                    if why:
                        return "aborted", f"{LIFT_FAILED}{step.name} to {step.storey}: {why}"
            except Cancelled:
                return "preempted", "preempted"
            except PathError as exc:
                return "aborted", f"{BLOCKED_LEG}{step.name}: {exc}"
            new_room = self.leg_done(step)
            hooks.status.set(route=self.remaining_route(leg.index))
            if new_room is not None:
                hooks.mark_room(new_room)
        return "succeeded", self.summary()

    def feedback_fields(self, leg, remaining_m):
        """The NavigateToRoomFeedback fields (but next_waypoint_position) while driving ``leg``."""
        return dict(waypoint_count=len(self.targets), current_room=self.current_room, next_waypoint=leg.step.name,
                    waypoint_index=leg.index, distance_remaining_m=remaining_m)

    def summary(self):
        """The success message of the run."""
        waited = self.waited["s"]
        wait_note = f", waited {waited:.0f} s for passages in use" if waited >= 0.5 else ""
        return f"reached {self.steps[-1].name}: {len(self.crossed)} rooms, {self.distance:.1f} m{wait_note}"
