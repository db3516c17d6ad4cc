"""Operator web GUI: one page and a JSON API on a stdlib HTTP server (no rospy).

The ROS side lives in a *backend* object (birs_planner.gui.api.Backend; the stack's is
birs_planner.gui.stack_backend, driven by ``nodes/operator_gui``); unit tests pass a fake one.
The request handler is birs_planner.gui.http_handler, the map pictures birs_planner.gui.map_pictures.
The server validates every request body strictly and answers:

* 200 with a JSON object on success;
* 400 ``{"error": ...}`` for bad input (the message names the field and the problem);
* 409 ``{"error": ...}`` when the request is valid but the fleet cannot take it now (no free robot);
* 503 ``{"error": "stack not running: <what> unavailable"}`` when the backend cannot reach ROS;
* 404 / 405 for unknown paths and methods; 500 (logged, no traceback sent) for bugs;
* 401 / 403 / 415 / 429 for requests refused by the access policy (birs_planner.gui.web_access):
  no or wrong token on a non-loopback binding, cross-origin or non-JSON POSTs, a Host that is not
  loopback on a loopback binding, too many wrong tokens. A refused request changes nothing.

API::

    GET  /api/building   storeys, active_storey, rooms (with storey, scan_age_days), doors,
                         door-less passages, transitions (lifts, stairs, ramps), equipment,
                         map changes, now
    GET  /api/map        the BIM grid's geometry, its storey, its overview picture (``image``,
                         north up, at most OVERVIEW_MAX_PX a side) and, when that is downscaled,
                         the full-resolution tiles (``tiles``: GET /api/map/tile.png?row=R&col=C)
    GET  /api/weights    {"weights": {name: value}, "names": [...]}
    POST /api/weights    {"weights": {every name: number}}           -> set_weights (persisted)
    POST /api/plan       {"goal": room, "start": room or "", "robot": name or ""}
                         -> route ("" start = the robot's room), with "robot": the one it is for
    POST /api/navigate   {"room": room, "confirm_hazard": bool, "share_room": bool, "robot": name or ""}
                         -> NavigateToRoom goal; answers {message, robot: the robot sent}
    POST /api/cancel     {"robot": name}                             -> cancels that robot's goal
    GET  /api/status     robot pose and room, navigation progress, live route, equipment, changes,
                         robots (the fleet: name, x, y, yaw, room, room_id, state, detail,
                         goal_room, route_rooms, holding, navigation) and reservations
                         ([{link, robot}]); both [] for a lone robot; active_storey (the
                         stack's, /birs/storey), map_storey (the grid's: GET /api/map again
                         when it changes), storey_change {storey, previous, transition, robot}
                         or null, lift_requests [{robot, lift, lift_name, from_storey,
                         to_storey, position, message, needs_confirmation, confirmed}]
    POST /api/lift/confirm  {"robot": name or ""}                   -> <robot namespace>/confirm_lift:
                         a person took the robot to the lift's other storey; 409 unless that
                         robot's lift request asks for a confirmation (birs_planner.gui.storey_panel)
    POST /api/storey     {"storey": name, "x": m, "y": m, "yaw": rad, "robot": name} (the spot
                         optional) -> /birs/set_storey: a person carried the robot to that storey;
                         400 with the map server's message when it refuses
    POST /api/export     {}                                          -> the planner's export: the BCF
                         file and the as-found IFC; answers {message, files: [{name, url}]}
    GET  /api/export/ID/NAME   one of those files, as an attachment (only files an export
                         of this server returned: the URL names no path)
    POST /api/campaign/preview  {"older_than_days": days >= 0, "coverage_target": 0-1, "rooms": [room],
                         "storey": name, "confirm_hazard": bool, "return_to_start": bool} (all
                         optional) -> the planner's scan campaign: rooms in visiting order
                         [{order, id, label, robot, why, viewpoints, predicted, time_s}], skipped
                         [{id, label, outcome, why}], distance_m, duration_s, message
    POST /api/campaign/start    the same and "max_duration" (s, 0 = no limit) -> ScanCampaign goal;
                         409 while a campaign this server started runs
    POST /api/campaign/cancel   {}                                  -> cancels it
    (GET /api/status has its "campaign": state idle, running or finished, room_index of
    room_count, room, robot, coverage, coverage_target, distance_m, eta_s, message, and when
    finished outcome and result {rooms [{outcome, reason, coverage_before, coverage_after}],
    rooms_done, ..., report}; birs_planner.gui.campaign_panel)

Fleet (the backend's ``robots()`` names robots; [] = a lone robot: no "robot" needed, answers
say "robot": ""). A robot's state is idle, driving, waiting, stopped (birs_planner.planning.fleet) or
unknown (never heard from). ``robot`` is validated as a robot name (birs_planner.planning.fleet) of the
fleet; "" or absent means: for plan and navigate, the nearest free robot (fleet.nearest_free_robot:
idle, with a pose, shortest route from its room to the goal, fleet.route_length; a plan is
previewed for it, not started), 409 when no robot is free; for cancel, nothing: a fleet's cancel
names the robot. A lone robot accepts only "" (there is no robot to choose). ``share_room``
sends the robot even when the goal room is another robot's mission (the supervisor's choice).
"""
from dataclasses import dataclass
import http.server
import math
import os
import threading
import uuid

from birs_planner import bim

from birs_planner.planning import fleet

from birs_planner.gui import campaign_panel, http_handler, storey_panel, web_access
from birs_planner.gui.api import Conflict, RequestError, bool_field, check_keys, parse_weights_body, scan_age_days, \
    text_field
from birs_planner.gui.map_pictures import OVERVIEW_MAX_PX, MapPictures
from birs_planner.model.weights import Weights

DEFAULT_WEB_ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "web"))
#: exports whose files the page may still download (older ones: export again)
MAX_EXPORTS = 8


@dataclass(frozen=True)
class GuiParams:
    """Parameters of the operator_gui node (``~<field>``)."""

    host: str = "127.0.0.1"  #: interface to listen on; 0.0.0.0 to serve a tablet on the robot's network
    port: int = 8080  #: 0 picks a free port (the node publishes the URL as ~url)
    service_namespace: str = "/birs"
    navigate_action: str = "navigate_to_room"
    changes_service: str = "/merger/get_changes"  #: live map changes; "" to use the database's only
    global_frame: str = "map"
    base_frame: str = "base_link"
    service_timeout: float = 2.0  #: seconds to wait for a service before answering 503
    token: str = ""  #: API token; "" = the stored one or a new one when host is not loopback (none on loopback)
    token_file: str = ""  #: where the token is kept (mode 0600); "" = $ROS_HOME/<node name>.token
    now: str = ""  #: fixed ISO date for scan ages (as the planner server's ~now); "" = wall clock
    web_root: str = ""  #: directory of index.html, app.js, style.css; "" = the package's web/
    overview_max_px: int = OVERVIEW_MAX_PX  #: longest side of the map overview; larger maps also get tiles
    robots: str = ""  #: fleet: the robots' names ("jackal1 jackal2", or a list); "" = a lone robot

    def __post_init__(self):
        if not self.host.strip():
            raise ValueError("host must not be empty")
        if isinstance(self.port, bool) or not isinstance(self.port, int) or not 0 <= self.port <= 65535:
            raise ValueError(f"port must be an integer in 0..65535, got {self.port!r}")
        if not (math.isfinite(self.service_timeout) and self.service_timeout > 0):
            raise ValueError(f"service_timeout must be a number > 0, got {self.service_timeout!r}")
        if self.now:
            bim.parse_time(self.now, "now")
        if self.token:
            web_access.check_token_text(self.token, "token")
        if isinstance(self.overview_max_px, bool) or not isinstance(self.overview_max_px, int) \
                or self.overview_max_px < 16:
            raise ValueError(f"overview_max_px must be an integer >= 16, got {self.overview_max_px!r}")
        if self.web_root and not os.path.isfile(os.path.join(self.web_root, "index.html")):
            raise ValueError(f"web_root {self.web_root!r} has no index.html")
        fleet.robot_names(self.robots, "robots")  # a bad or repeated name fails here, at start-up

    @property
    def robot_names(self):
        """The fleet's robot names, in the given order ([] = a lone robot)."""
        return fleet.robot_names(self.robots, "robots")


# -- the server --------------------------------------------------------------------------------------
class _HttpServer(http.server.ThreadingHTTPServer):
    daemon_threads = True
    #: the listen backlog: socketserver's 5 overflows when a few tablets reconnect at once, and a
    #: dropped SYN costs the client a 1 s retransmission (measured: p99 1.03 s with 20 pollers)
    request_queue_size = 128


class OperatorGuiServer:
    """Serves the page from ``web_root`` and the API backed by ``backend``.

    ``start()`` runs it on a daemon thread; ``serve_forever()`` in the caller's thread.
    ``log(text)`` receives one line per error (default: print to stderr). ``token``: the API
    token (None = no token needed); see web_access for who may do what. ``overview_max_px``: the
    map overview's longest side (see MapPictures).
    """

    def __init__(self, backend, host="127.0.0.1", port=8080, web_root="", log=None, token=None,
                 overview_max_px=OVERVIEW_MAX_PX):
        self.backend = backend
        self.access = web_access.AccessPolicy(host, token)
        self.web_root = os.path.realpath(web_root or DEFAULT_WEB_ROOT)
        if not os.path.isfile(os.path.join(self.web_root, "index.html")):
            raise ValueError(f"web root {self.web_root} has no index.html")
        self.log = log or (lambda text: print(f"operator_gui: {text}", flush=True))
        self.overview_max_px = overview_max_px
        self._pictures = None  # MapPictures of the latest grid
        self._pictures_lock = threading.Lock()
        self._exports = {}  # export id -> {file name: path}: what /api/export/ID/NAME may serve
        self._exports_lock = threading.Lock()
        self.httpd = _HttpServer((host, port), self._handler_class())
        self._thread = None

    @property
    def port(self):
        return self.httpd.server_address[1]

    @property
    def url(self):
        """The page's address, without the token."""
        host = self.httpd.server_address[0]
        return f"http://{'localhost' if host in ('127.0.0.1', '0.0.0.0', '') else host}:{self.port}/"

    def login_url(self, host=None):
        """The address to open once on a tablet: with ``?token=`` when a token is needed."""
        base = self.url if host is None else f"http://{host}:{self.port}/"
        return base + (f"?token={self.access.token}" if self.access.token_required else "")

    def start(self):
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="operator_gui_http", daemon=True)
        self._thread.start()
        return self

    def serve_forever(self):
        self.httpd.serve_forever()

    def shutdown(self):
        self.httpd.shutdown()
        self.httpd.server_close()

    # -- API implementation (method, path) -> callable(body) -> (status, payload) -----------------
    def api_building(self):
        b = self.backend.building()
        now = self.backend.now()
        for room in b["rooms"]:
            room["scan_age_days"] = scan_age_days(room.get("last_scan", ""), now)
        b["now"] = bim.format_time(now)
        return b

    def pictures(self):
        """MapPictures of the backend's current grid (a new grid object: new pictures)."""
        grid = self.backend.semantic_map()
        with self._pictures_lock:
            if self._pictures is None or self._pictures.grid is not grid:
                self._pictures = MapPictures(grid, self.overview_max_px)
            return self._pictures

    def api_map(self):
        storey = self.backend.map_storey()  # before the grid: a newer grid is at worst fetched again
        pictures = self.pictures()
        return {**pictures.meta(id(pictures.grid)), "storey": storey}

    def api_weights(self):
        return {"weights": self.backend.weights().to_dict(), "names": Weights.names()}

    def api_set_weights(self, body):
        weights = parse_weights_body(body)
        return {"message": self.backend.set_weights(weights), "weights": weights.to_dict()}

    def robot_field(self, body):
        """The robot ``body`` names: "" (none given) or a robot of the fleet; RequestError naming a
        bad or unknown one."""
        try:
            name = fleet.check_robot_name(text_field(body, "robot", required=False), "robot", empty_ok=True)
        except ValueError as exc:
            raise RequestError(str(exc)) from None
        names = self.backend.robots()
        if name and not names:
            raise RequestError(f"robot: {name!r}: this operator GUI drives a lone robot (its ~robots is empty)")
        if name and name not in names:
            raise RequestError(f"robot: no robot {name!r} in the fleet ({', '.join(names)})")
        return name

    def nearest_free_robot(self, goal):
        """(name, route) of the free robot whose route to ``goal`` is shortest (the route planned
        for it from its room: a preview). RequestError when the planner refused ``goal`` for every
        free robot (e.g. an unknown room); Conflict saying why each robot was passed over when no
        robot is free."""
        routes, refusals = {}, {}

        def length(state):  # asked for the free robots with a pose only (fleet.nearest_free_robot)
            if not state.room_id:
                refusals[state.robot] = "in no room"
                return None
            try:
                routes[state.robot] = self.backend.plan(state.room_id, goal, state.robot)
            except RequestError as exc:
                refusals[state.robot] = str(exc)
                return None
            return fleet.route_length((state.x, state.y), routes[state.robot]["waypoints"])

        states = sorted(self.backend.robot_states(), key=lambda s: s.robot)
        name, _ = fleet.nearest_free_robot(states, length)
        if name is not None:
            return name, routes[name]
        planner_said = {text for text in refusals.values() if text != "in no room"}
        if planner_said and all(r in refusals for r in (s.robot for s in states if s.free and s.has_pose)):
            raise RequestError("; ".join(sorted(planner_said)))  # the goal, not the fleet, is the problem
        reasons = [f"{s.robot} is {s.state}" + (f" ({s.detail})" if s.detail else "") if not s.free
                   else f"{s.robot}'s position is unknown" if not s.has_pose else f"{s.robot}: {refusals[s.robot]}"
                   for s in states]
        raise Conflict(f"no free robot for {goal}: {'; '.join(reasons) or 'the fleet has no robot'} "
                       "(choose a robot, or wait for one to be idle)")

    def api_plan(self, body):
        check_keys(body, required={"goal"}, optional={"start", "robot"})
        start, goal, robot = text_field(body, "start", required=False), text_field(body, "goal"), self.robot_field(body)
        if robot or not self.backend.robots():
            return {**self.backend.plan(start, goal, robot), "robot": robot}
        robot, route = self.nearest_free_robot(goal)
        if start:  # planned from the robot's room to choose it; the supervisor asked from elsewhere
            route = self.backend.plan(start, goal, robot)
        return {**route, "robot": robot}

    def api_navigate(self, body):
        check_keys(body, required={"room"}, optional={"confirm_hazard", "share_room", "robot"})
        room, robot = text_field(body, "room"), self.robot_field(body)
        confirm, share = bool_field(body, "confirm_hazard"), bool_field(body, "share_room")
        if not robot and self.backend.robots():
            robot, _ = self.nearest_free_robot(room)
        return {"message": self.backend.navigate(room, confirm, robot, share), "robot": robot}

    def api_cancel(self, body):
        check_keys(body, optional={"robot"})
        robot, names = self.robot_field(body), self.backend.robots()
        if names and not robot:  # no "the current goal" in a fleet: each robot has its own
            raise RequestError(f"missing field(s): robot (the robot whose goal to cancel: {', '.join(names)})")
        return {"message": self.backend.cancel(robot)}

    def api_status(self):
        status = self.backend.status()
        status.setdefault("robots", [])
        status.setdefault("reservations", [])
        status.setdefault("campaign", campaign_panel.idle_state())
        for key, absent in (("active_storey", ""), ("map_storey", ""), ("storey_change", None), ("lift_requests", [])):
            status.setdefault(key, absent)
        return status

    def api_lift_confirm(self, body):
        robot = storey_panel.parse_lift_confirm_body(body)
        storey_panel.request_to_confirm(self.backend.lift_requests(), robot)
        return {"success": True, "message": self.backend.confirm_lift(robot), "robot": robot}

    def api_storey(self, body):
        message, storey = self.backend.set_storey(storey_panel.parse_storey_body(body, self.robot_field(body)))
        return {"success": True, "message": message, "storey": storey}

    def api_campaign_preview(self, body):
        return self.backend.campaign_preview(campaign_panel.parse_campaign_body(body))

    def api_campaign_start(self, body):
        return {"message": self.backend.campaign_start(campaign_panel.parse_campaign_body(body, start=True))}

    def api_campaign_cancel(self, body):
        check_keys(body)
        return {"message": self.backend.campaign_cancel()}

    def api_export(self, body):
        check_keys(body)
        message, paths = self.backend.export()
        export_id = uuid.uuid4().hex  # unguessable: the download URL is the capability
        files = {os.path.basename(p): p for p in paths}
        with self._exports_lock:
            self._exports[export_id] = files
            while len(self._exports) > MAX_EXPORTS:  # the oldest first (dicts keep insertion order)
                self._exports.pop(next(iter(self._exports)))
        return {"message": message,
                "files": [{"name": n, "url": f"/api/export/{export_id}/{n}"} for n in sorted(files)]}

    def export_file(self, path):
        """(file name, bytes) of ``/api/export/ID/NAME``; RequestError when it names no file an
        export returned."""
        parts = path.split("/")
        with self._exports_lock:
            files = self._exports.get(parts[3]) if len(parts) == 5 else None
        if not files or parts[4] not in files:
            raise RequestError(f"no such export file: {path} (export again)")
        try:
            with open(files[parts[4]], "rb") as f:
                return parts[4], f.read()
        except OSError as exc:
            raise RequestError(f"export file {parts[4]} is gone: {exc.strerror}") from None

    def _handler_class(self):
        get_routes = {"/api/building": self.api_building, "/api/map": self.api_map,
                      "/api/weights": self.api_weights, "/api/status": self.api_status}
        post_routes = {"/api/weights": self.api_set_weights, "/api/plan": self.api_plan,
                       "/api/navigate": self.api_navigate, "/api/cancel": self.api_cancel,
                       "/api/export": self.api_export, "/api/campaign/preview": self.api_campaign_preview,
                       "/api/campaign/start": self.api_campaign_start, "/api/campaign/cancel": self.api_campaign_cancel,
                       "/api/lift/confirm": self.api_lift_confirm, "/api/storey": self.api_storey}
        return http_handler.handler_class(self, get_routes, post_routes)
