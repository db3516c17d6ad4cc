"""The operator page's API contract without its server (no rospy): the Backend the server asks
(birs_planner.gui.operator_gui; the node's is birs_planner.gui.stack_backend), the request errors
the server turns into HTTP statuses (400, 409, 503), and the pure helpers that validate request
bodies and make answers JSON-safe."""
import json
import math

from birs_planner import bim

from birs_planner.planning import hypergraph

from birs_planner.model.weights import Weights


class BackendUnavailable(Exception):
    """The stack cannot be reached; the message says what is missing (HTTP 503)."""


class RequestError(ValueError):
    """Bad input from the page or refused by the stack; the message says why (HTTP 400)."""


class Conflict(RequestError):
    """A valid request the fleet cannot take now (no free robot); the message says why (HTTP 409)."""


class Backend:
    """What the server needs from the robot. Every method may raise BackendUnavailable
    (stack down) or RequestError (input refused by the stack)."""

    def building(self):
        """{"name", "storeys": [names], "active_storey", "rooms": [room dicts], "doors", "passages",
        "equipment", "changes"}. The stack works on its active storey only (the robot, the BIM grid).
        A room dict has id, name, long_name, label, storey, center [x, y], area_m2, footprint
        [[x, y]...], wall_materials, has_curtain_wall, last_scan (ISO or ""), coverage (0-1 of its
        free area the lidar observed over all missions, None = never measured), hazard_level,
        construction_activity, equipment_ids; a door dict id, name, storey, center, width,
        back_room_id, swing_room_id, has_swing; a passage dict (door-less) id, name, kind
        ("opening", "virtual" or "open_boundary"), storey, center [x, y], normal [x, y] (across it,
        room_a to room_b), width, room_a, room_b; "transitions": the lifts, stairs and ramps
        (birs_msgs/Transition: id, name, kind "lift", "stair" or "ramp", position [x, y], storeys,
        passable, source), drawn on each storey they serve."""
        raise NotImplementedError

    def now(self):
        """The time scan ages are measured at (aware datetime)."""
        return bim.now_utc()

    def semantic_map(self):
        """The BIM grid (birs_planner.grid.gridmap.GridMap)."""
        raise NotImplementedError

    def map_storey(self):
        """The storey semantic_map()'s grid is of ("" = not said)."""
        return ""

    def weights(self):
        """The planner's current Weights."""
        raise NotImplementedError

    def set_weights(self, weights):
        """Persist ``weights`` (a valid Weights); returns a message."""
        raise NotImplementedError

    def robots(self):
        """Names of the fleet's robots the page drives; [] = a lone robot (``robot`` is always "")."""
        return []

    def robot_states(self):
        """birs_planner.planning.fleet.RobotState of each robot of robots(), as last heard (a robot never
        heard: NaN pose, state "unknown"); the nearest free robot is chosen among them."""
        return []

    def plan(self, start, goal, robot=""):
        """Route dict: semantic_path [{kind ("room", "door" or "passage"), id, name, position
        [x, y], weight, and passage_kind for a passage}], waypoints [[x, y]], total_weight,
        warning, hazard_rooms, avoided_hazards, message, start, goal, storey (the one the route
        stays on). Start and goal on different storeys: RequestError with the planner's message.
        ``robot`` (a fleet): the route is planned for it (the narrow links other robots' routes
        cross weigh more) and ``start`` "" is its room; it is a preview: no mission starts."""
        raise NotImplementedError

    def navigate(self, room, confirm_hazard, robot="", share_room=False):
        """Send a NavigateToRoom goal (to ``robot``'s action server in a fleet); returns a message."""
        raise NotImplementedError

    def cancel(self, robot=""):
        """Cancel the current goal (of ``robot`` in a fleet); returns a message."""
        raise NotImplementedError

    def status(self):
        """{"pose": {x, y, yaw} or None, "pose_error", "room" (label of the robot's room on the
        active storey, "" if none), "navigation": {state, goal, message, feedback}, "route":
        [[x, y]], "equipment": [...], "changes": [...], "stack": {"ok", "message"}}; a fleet adds
        "robots" [{name, x, y, yaw, room, room_id, state, detail, goal_room, route_rooms, holding,
        navigation}] and "reservations" [{link, robot}] (the server fills [] when absent); "campaign":
        the scan campaign's progress (campaign_panel.CampaignProgress.snapshot; the server fills
        an idle one when absent); "active_storey" (the stack's, "" = not known), "map_storey"
        (the grid's), "storey_change" ({storey, previous, transition, robot} of the last
        /birs/storey, or None) and "lift_requests" (lift_requests()); the server fills "", ""
        None and [] when absent."""
        raise NotImplementedError

    def lift_requests(self):
        """The robots at or in a lift now (gui.storey_panel.LiftRequests.active): [{robot, lift,
        lift_name, from_storey, to_storey, position, message, needs_confirmation, confirmed}]."""
        return []

    def confirm_lift(self, robot=""):
        """Tell ``robot``'s waypoint follower that a person took it to the lift's other storey
        (``<robot namespace>/confirm_lift``); returns its message, Conflict when it refuses."""
        raise NotImplementedError

    def set_storey(self, request):
        """Switch the stack to ``request.storey`` (a gui.storey_panel.StoreyRequest: a person
        carried the robot there, to ``request.pose`` or where it is) with /birs/set_storey;
        returns (its message, the storey's name), RequestError with the map server's message
        when it refuses."""
        raise NotImplementedError

    def export(self):
        """Export the findings for the BIM team (the planner's export service); returns
        (message, [absolute paths of the files written])."""
        raise NotImplementedError

    def campaign_preview(self, request):
        """The scan campaign the planner plans for ``request`` (a campaign_panel.CampaignRequest),
        from where the robots are, as campaign_panel.preview_json shapes it; RequestError with
        the planner's reason when it refuses (an unknown room or storey, the robot in no room)."""
        raise NotImplementedError

    def campaign_start(self, request):
        """Start the scan campaign of ``request`` (the ScanCampaign action); returns a message;
        Conflict while the one started before runs."""
        raise NotImplementedError

    def campaign_cancel(self):
        """Cancel the running scan campaign; returns a message."""
        raise NotImplementedError


# -- pure helpers ---------------------------------------------------------------------------------
def scan_age_days(last_scan, now):
    """The planner's scan age (hypergraph.scan_age_days) of ``last_scan`` (ISO text, "" = never),
    in days to 0.01; None when never scanned."""
    if not last_scan:
        return None
    return round(hypergraph.scan_age_days(bim.parse_time(last_scan, "last_scan"), now), 2)


def parse_weights_body(body):
    """``{"weights": {...}}`` -> Weights. Every weight must be given (the API replaces them all);
    the values are validated by Weights itself (numbers, finite, >= 0, thresholds ordered)."""
    check_keys(body, required={"weights"})
    values = body["weights"]
    if not isinstance(values, dict):
        raise RequestError(f"weights must be an object of name: number, got {type(values).__name__}")
    missing = [n for n in Weights.names() if n not in values]
    if missing:
        raise RequestError(f"missing weight(s): {', '.join(missing)}")
    try:
        return Weights.from_dict(values)
    except ValueError as exc:
        raise RequestError(str(exc)) from None


def json_safe(value):
    """``value`` with every NaN or infinity replaced by None (JSON has no such numbers, and one
    bad reading, e.g. a NaN pose, must not make the whole status unreadable)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def check_keys(body, required=(), optional=()):
    if not isinstance(body, dict):
        raise RequestError(f"request body must be a JSON object, got {type(body).__name__}")
    unknown = sorted(set(body) - set(required) - set(optional))
    if unknown:
        raise RequestError(f"unknown field(s): {', '.join(unknown)}")
    missing = [k for k in required if k not in body]
    if missing:
        raise RequestError(f"missing field(s): {', '.join(missing)}")


def text_field(body, key, required=True):
    value = body.get(key, "")
    if not isinstance(value, str):
        raise RequestError(f"{key} must be a string, got {json.dumps(value)}")
    value = value.strip()
    if required and not value:
        raise RequestError(f"{key} must not be empty")
    return value


def bool_field(body, key):
    """``body[key]``, false when absent; RequestError unless it is true or false."""
    value = body.get(key, False)
    if not isinstance(value, bool):
        raise RequestError(f"{key} must be true or false, got {json.dumps(value)}")
    return value


def parse_reservations(entries):
    """Fleet reservations "LINK ROBOT" (birs_msgs/Fleet) -> [{"link", "robot"}] (a link name may
    hold spaces: the robot is the last word)."""
    pairs = (str(e).strip().rsplit(" ", 1) for e in entries)
    return [{"link": p[0], "robot": p[1]} for p in pairs if len(p) == 2]
