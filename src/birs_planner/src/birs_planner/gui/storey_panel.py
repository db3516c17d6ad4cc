"""The operator page's storeys and lifts without ROS (issue 37): the robots waiting at a lift
(/birs/lift_requests, LiftRequests), which of them wait for the supervisor to confirm a ride a
person did (there is no lift interface), and the request bodies of "the robot is on that storey
now" (POST /api/lift/confirm) and "robot carried to this storey" (POST /api/storey). The node
calls the services: ``<robot namespace>/confirm_lift`` (std_srvs/Trigger, the waypoint
follower's) and /birs/set_storey (the map server's)."""
from dataclasses import dataclass
import json
import math
import re
import threading
from typing import Optional, Tuple

from birs_planner.planning import fleet
from birs_planner.gui.api import Conflict, RequestError, check_keys, text_field

#: The waypoint follower's service, in its robot's namespace: a person took the robot up or down.
CONFIRM_LIFT_SERVICE = "/confirm_lift"
#: A request that asks the supervisor ("robot at lift A1 on Level 0: take it to Level 1, then
#: confirm"): the follower found no lift interface, so a person rides with the robot.
ASKS_CONFIRMATION = re.compile(r"\bconfirm\b", re.IGNORECASE)


def confirm_lift_service(robot):
    """The confirm_lift service of ``robot``: /confirm_lift for the lone robot (""), /NAME/confirm_lift."""
    return fleet.robot_topic(robot, CONFIRM_LIFT_SERVICE)


def asks_confirmation(message):
    return bool(ASKS_CONFIRMATION.search(message or ""))


def robot_text(robot):
    return robot or "the robot"


class LiftRequests:
    """The robots at or in a lift, keyed by robot: /birs/lift_requests sends one message per
    change, an active one replaces that robot's request and an inactive one ends it. Each request
    is the page's dict (stack_json.lift_request_to_json) with ``needs_confirmation`` (its message
    asks the supervisor) and ``confirmed`` (the supervisor did; the robot is not out yet)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._by_robot = {}

    def update(self, request):
        with self._lock:
            if request["active"]:
                self._by_robot[request["robot"]] = {**request, "needs_confirmation": asks_confirmation(
                    request["message"]), "confirmed": False}
            else:
                self._by_robot.pop(request["robot"], None)

    def active(self):
        """The active requests, by robot name (the lone robot's "" first)."""
        with self._lock:
            return [dict(self._by_robot[robot]) for robot in sorted(self._by_robot)]

    def mark_confirmed(self, robot):
        with self._lock:
            if robot in self._by_robot:
                self._by_robot[robot]["confirmed"] = True


def request_to_confirm(requests, robot):
    """The request of ``robot`` among ``requests`` (LiftRequests.active()) that waits for the
    supervisor; Conflict saying why there is none."""
    by_robot = {r["robot"]: r for r in requests}
    request = by_robot.get(robot)
    if request is None:
        at_lifts = ", ".join(f"{robot_text(r['robot'])} at {r['lift_name']}" for r in requests)
        raise Conflict(f"{robot_text(robot)} is not waiting at a lift: nothing to confirm"
                       + (f" (at a lift now: {at_lifts})" if at_lifts else ""))
    if not request["needs_confirmation"]:
        raise Conflict(f"{robot_text(robot)} rides lift {request['lift_name']} with the lift's own interface: "
                       "nothing to confirm")
    return request


def parse_lift_confirm_body(body):
    """``{"robot": name}`` ("" or absent: the lone robot) -> the robot's name; RequestError for a
    name that cannot be a robot's."""
    check_keys(body, optional={"robot"})
    try:
        return fleet.check_robot_name(text_field(body, "robot", required=False), "robot", empty_ok=True)
    except ValueError as exc:
        raise RequestError(str(exc)) from None


@dataclass(frozen=True)
class StoreyRequest:
    """Switch the stack to ``storey`` (a person carried the robot there), with the robot at
    ``pose`` (x, y, yaw in the map frame; None: where it is now)."""

    storey: str
    pose: Optional[Tuple[float, float, float]] = None
    robot: str = ""  #: the robot carried ("" = the lone robot, or not said)

    def summary(self):
        where = f" at ({self.pose[0]:.2f}, {self.pose[1]:.2f})" if self.pose else ""
        return f"{robot_text(self.robot)} carried to storey {self.storey}{where}"


def _coordinate(body, key, meaning):
    """``body[key]`` as a finite float, None when absent or null."""
    value = body.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RequestError(f"{key} must be a finite number ({meaning}), got {json.dumps(value)}")
    return float(value)


def parse_storey_body(body, robot=""):
    """``{"storey": name, "x": m, "y": m, "yaw": rad}`` (the spot optional: x and y together,
    yaw only with them, 0 when absent) -> StoreyRequest of ``robot`` (checked by the caller)."""
    check_keys(body, required={"storey"}, optional={"x", "y", "yaw", "robot"})
    storey = text_field(body, "storey")
    x, y = _coordinate(body, "x", "metres on the map"), _coordinate(body, "y", "metres on the map")
    yaw = _coordinate(body, "yaw", "the heading in radians")
    if (x is None) != (y is None):
        raise RequestError("give both x and y (the robot's spot on the map), or neither (it stays where it is)")
    if x is None:
        if yaw is not None:
            raise RequestError("yaw needs the spot too: give x and y with it")
        return StoreyRequest(storey=storey, robot=robot)
    return StoreyRequest(storey=storey, pose=(x, y, yaw or 0.0), robot=robot)
