"""The locator's survey of a room, as a state machine without ROS.

A survey (the locator's ``~start_survey``) goes through these phases, one survey at a time:

1. *refusals*: a request naming a robot the locator does not hear, or arriving while another
   survey runs, is refused before anything happens;
2. *in progress*: the survey is recorded (``~survey_in_progress``) before the room is claimed, so a
   locator that dies mid-survey reports it as aborted, and releases the claim, when respawned
   (:func:`interrupted_survey`);
3. *claim*: the room is claimed for the robot's mission; a planner that refuses it
   (:class:`RoomClaimed`) refuses the survey, with nothing to report;
4. *running*: "running: ROOM" is published, the path planned (:func:`uwb_equipment.survey.survey_path`)
   and driven (:func:`drive_waypoints`), every anchor heard located and registered;
5. *outcome*: the claim is given back and "succeeded" or "failed" reported with the summary
   (:func:`survey_summary`).

:class:`SurveyRunner` drives the phases; the node supplies the ROS side through a *ports* object
(see :class:`SurveyRunner`) and a *log* object (``info``, ``warn``, ``error`` taking a text).
"""
from dataclasses import dataclass, field
import math
import threading

from birs_planner.planning import fleet
from birs_planner.planning.mission import SURVEY_RUNNING
from uwb_equipment.survey import survey_path

#: Positions per anchor a survey locates from when the request asks for 0.
DEFAULT_SURVEY_POSITIONS = 70
#: Fewest positions a survey request may ask for.
MIN_SURVEY_POSITIONS = 4
#: What a ``goto`` of :func:`drive_waypoints` returns when a waypoint's goal timed out.
GOAL_TIMED_OUT = object()


class RoomClaimed(Exception):
    """The planner refused the survey's room (another robot's mission holds it): nothing was driven."""


@dataclass
class SurveyOutcome:
    """What a survey request answers: success, a message, the equipment located (Equipment items)."""

    success: bool
    message: str
    equipment: list = field(default_factory=list)


def survey_robot(requested, default_robot, robots):
    """The robot a survey request drives: its ``robot``, else ~robot; ValueError when that is not
    a robot name, or, in a fleet, not one of ~robots (the locator would not hear its ranges)."""
    robot = fleet.check_robot_name(requested, "robot", empty_ok=True) or default_robot
    if robots and robot not in robots:
        listed = ", ".join(robots)
        raise ValueError(f"robot {robot!r} is not one of ~robots ({listed})" if robot else
                         f"name the robot that drives the survey (one of ~robots: {listed})")
    return robot


def survey_positions(requested):
    """Positions per anchor of a request's ``positions`` (0 = the default); ValueError below 4."""
    count = int(requested) or DEFAULT_SURVEY_POSITIONS
    if count < MIN_SURVEY_POSITIONS:
        raise ValueError(f"positions must be at least {MIN_SURVEY_POSITIONS} (or 0 for "
                         f"{DEFAULT_SURVEY_POSITIONS}), got {count}")
    return count


def interrupted_survey(was):
    """(room, robot, text) of the survey a previous locator run was driving when it died
    (``was``: its ``~survey_in_progress``, a dict, or anything else when damaged)."""
    room = str(was.get("room", "?")) if isinstance(was, dict) else "?"
    robot = str(was.get("robot", "")) if isinstance(was, dict) else ""
    text = (f"survey of {room} aborted: the locator restarted during it and its ranges are lost; "
            f"call ~start_survey again")
    return room, robot, text


def waypoint_poses(waypoints):
    """(x, y, yaw) of each waypoint, facing the next one (the last keeps the previous heading's
    rule: facing itself gives yaw 0)."""
    poses = []
    for k, (x, y) in enumerate(waypoints):
        nx, ny = waypoints[min(k + 1, len(waypoints) - 1)]
        yaw = math.atan2(ny - y, nx - x) if (nx, ny) != (x, y) else 0.0
        poses.append((x, y, yaw))
    return poses


def drive_waypoints(waypoints, goto, log, stopped=lambda: False):
    """Drive to each waypoint in turn with ``goto(x, y, yaw)`` (None when reached,
    :data:`GOAL_TIMED_OUT`, or why it was not reached); a waypoint that fails is logged and
    skipped. Stops early when ``stopped()``. Returns how many waypoints were reached."""
    reached = 0
    for k, (x, y, yaw) in enumerate(waypoint_poses(waypoints)):
        if stopped():
            break
        failure = goto(x, y, yaw)
        if failure is GOAL_TIMED_OUT:
            log.warn(f"survey waypoint {k + 1}/{len(waypoints)} ({x:.2f}, {y:.2f}) timed out; skipping it")
        elif failure is not None:
            log.warn(f"survey waypoint {k + 1}/{len(waypoints)} ({x:.2f}, {y:.2f}) not reached "
                     f"({failure}); skipping it")
        else:
            reached += 1
    return reached


def survey_summary(room_name, reached, n_waypoints, located, notes):
    """(summary logged, SurveyOutcome) of a survey that ran: it succeeds when it located an anchor."""
    summary = (f"{room_name}: reached {reached}/{n_waypoints} waypoints, located {len(located)} anchor(s)"
               + (f" ({', '.join(e.id for e in located)})" if located else "")
               + (f"; {'; '.join(notes)}" if notes else ""))
    return summary, SurveyOutcome(success=bool(located), message=summary if located else
                                  summary + " — no anchor could be located", equipment=located)


class SurveyRunner:
    """Runs one survey at a time through ``ports``, an object with:

    * ``mark_in_progress(info)``, ``clear_in_progress()``: the ``~survey_in_progress`` record;
    * ``start_mission(robot, room, share_room)`` -> (success, message) through ``plan_service``,
      ``release_mission(robot)`` -> (granted, message) through ``reserve_service``;
    * ``publish_status(robot, state, text)``, ``report(outcome, room, text, robot)``;
    * ``building()`` -> (Building, the active storey), ``free_space_grid(timeout)`` -> GridMap,
      ``robot_xy(robot)`` -> (x, y) or None, ``drive(waypoints, robot)`` -> waypoints reached.

    ``locating`` (a :class:`uwb_equipment.locating.Locating`) holds the ranges. ``lock`` guards
    :attr:`running` (the node's range callbacks read it: no live locating while a survey collects);
    ``errors``: the exception types, besides ValueError and KeyError, a port may raise for a failed
    survey (the ROS service errors).
    """

    def __init__(self, ports, locating, log, default_robot="", robots=(), clearance=0.5, lane_spacing=2.0,
                 plan_service="", reserve_service="", lock=None, errors=()):
        self.ports, self.locating, self.log = ports, locating, log
        self.plan_service, self.reserve_service = plan_service, reserve_service
        self.default_robot, self.robots = default_robot, list(robots)
        self.clearance, self.lane_spacing = clearance, lane_spacing
        self.lock = lock or threading.Lock()
        self.service_errors = tuple(errors)  # a planner that does not answer
        self.errors = (ValueError, KeyError) + self.service_errors
        self.running = False

    def claim_room(self, robot, room, share_room):
        """Claim ``room`` for ``robot``'s survey mission in the planner server. True when claimed, False
        when there is no robot to claim it for or the planner server does not answer (a lone robot:
        nothing to keep apart). RoomClaimed with the planner's message when it refuses."""
        if not robot:
            return False
        try:
            success, message = self.ports.start_mission(robot, room, share_room)
        except self.service_errors as exc:
            self.log.warn(f"cannot claim {room} for {robot}'s survey via {self.plan_service} ({exc}); "
                          f"surveying without a claim")
            return False
        if not success:
            raise RoomClaimed(message)
        return True

    def release_room(self, robot):
        """Give back ``robot``'s room claim (and any passage it holds): its survey is over."""
        try:
            granted, message = self.ports.release_mission(robot)
        except self.service_errors as exc:
            self.log.warn(f"cannot release {robot}'s survey room via {self.reserve_service} ({exc})")
            return
        if not granted:
            self.log.warn(f"the planner did not release {robot}'s survey room: {message}")

    def room_polygon(self, room):
        """(outline, name) of a room of the active storey (the robot cannot drive to another)."""
        building, storey = self.ports.building()
        r = building.room(room)  # KeyError naming the known rooms
        if r.storey != storey:
            raise ValueError(f"room {r.label} is on storey {r.storey or '(none)'}; the robot is on storey "
                             f"{storey or '(none)'}")
        return list(r.footprint), r.name or r.id

    def report_interrupted(self, was):
        """A survey this node's previous run was driving when it died is over: say so."""
        room, robot, text = interrupted_survey(was)
        self.log.error(text)
        if robot:  # its room claim outlived the survey
            self.release_room(robot)
        self.ports.report("aborted", room, text, robot)

    def start(self, room, positions, share_room, requested_robot):
        """Run a survey request; its :class:`SurveyOutcome` (refusals included)."""
        try:
            robot = survey_robot(requested_robot, self.default_robot, self.robots)
        except ValueError as exc:
            return SurveyOutcome(success=False, message=str(exc))
        with self.lock:
            if self.running:
                return SurveyOutcome(success=False, message="a survey is already running")
            self.running = True
        ports = self.ports
        # set before the claim: a locator that dies after claiming releases the claim when respawned
        ports.mark_in_progress({"room": room, "positions": int(positions), "robot": robot})
        outcome, claimed = None, False
        try:
            claimed = self.claim_room(robot, room, share_room)
            ports.publish_status(robot, SURVEY_RUNNING, room)  # a mission starts
            outcome = self._survey(room, positions, robot)
        except RoomClaimed as exc:  # refused before it started: no mission to report
            ports.clear_in_progress()
            self.log.warn(f"survey of {room!r} by {robot} refused: {exc}")
            return SurveyOutcome(success=False, message=str(exc))
        except self.errors as exc:
            text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
            self.log.error(f"survey of {room!r} failed: {text}")
            outcome = SurveyOutcome(success=False, message=text)
        except Exception as exc:  # a survey bug must not take the node (and live locating) down
            self.log.error(f"survey of {room!r} failed unexpectedly: {exc!r}")
            outcome = SurveyOutcome(success=False, message=f"internal error: {exc!r}")
        finally:
            if claimed:
                self.release_room(robot)
            with self.lock:
                self.running = False
            if outcome is not None:  # None: refused, or shutting down mid-survey (the next run reports it)
                ports.clear_in_progress()
                ports.report("succeeded" if outcome.success else "failed", room, outcome.message, robot)
        return outcome

    def _survey(self, room, positions, robot):
        ports = self.ports
        count = survey_positions(positions)
        polygon, room_name = self.room_polygon(room)
        grid = ports.free_space_grid(timeout=5.0)
        waypoints = survey_path(grid, polygon, self.clearance, self.lane_spacing, ports.robot_xy(robot))
        self.log.info(f"surveying {room_name}{f' with {robot}' if robot else ''}: {len(waypoints)} waypoints")
        self.locating.clear()
        reached = ports.drive(waypoints, robot)
        located, notes = self.locating.locate_heard(count)
        self.locating.register_pending()
        summary, outcome = survey_summary(room_name, reached, len(waypoints), located, notes)
        self.log.info(summary)
        return outcome
