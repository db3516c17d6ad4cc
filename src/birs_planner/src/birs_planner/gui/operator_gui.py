"""Operator web GUI: one page and a JSON API on a stdlib HTTP server (no rospy).

The ROS side lives in a *backend* object (``nodes/operator_gui``); unit tests pass a fake one.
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
                         door-less passages, equipment, map changes, now
    GET  /api/map        the BIM grid's geometry, its overview picture (``image``, north up,
                         at most OVERVIEW_MAX_PX a side) and, when that is downscaled, the
                         full-resolution tiles (``tiles``: GET /api/map/tile.png?row=R&col=C)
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
                         ([{link, robot}]); both [] for a lone robot
    POST /api/export     {}                                          -> the planner's export: the BCF
                         file and the as-found IFC; answers {message, files: [{name, url}]}
    GET  /api/export/ID/NAME   one of those files, as an attachment (only files an export
                         of this server returned: the URL names no path)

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
import json
import math
import mimetypes
import os
import struct
import threading
import traceback
import urllib.parse
import uuid
import zlib

import numpy as np

from birs_planner import bim

from birs_planner.planning import fleet

from birs_planner.planning import hypergraph

from birs_planner.gui import web_access
from birs_planner.model.weights import Weights

DEFAULT_WEB_ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "web"))
MAX_BODY_BYTES = 64 * 1024
#: exports whose files the page may still download (older ones: export again)
MAX_EXPORTS = 8
EXPORT_TYPES = {".bcfzip": "application/zip", ".ifc": "application/x-step", ".json": "application/json",
                ".html": "text/html; charset=utf-8"}
#: Fixed here because mimetypes depends on the host's /etc/mime.types (browsers refuse a
#: stylesheet served with the wrong type).
CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                 ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png",
                 ".ico": "image/x-icon", ".json": "application/json"}


#: Longest side of the map's overview picture, pixels: what a screen shows whole; larger maps
#: are shrunk to it and sent as TILE_CELLS-square full-resolution tiles as the page zooms in.
OVERVIEW_MAX_PX = 2048
TILE_CELLS = 512


class BackendUnavailable(Exception):
    """The stack cannot be reached; the message says what is missing (HTTP 503)."""


class RequestError(ValueError):
    """Bad input from the page or refused by the stack; the message says why (HTTP 400)."""


class Conflict(RequestError):
    """A valid request the fleet cannot take now (no free robot); the message says why (HTTP 409)."""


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
        room_a to room_b), width, room_a, room_b."""
        raise NotImplementedError

    def now(self):
        """The time scan ages are measured at (aware datetime)."""
        return bim.now_utc()

    def semantic_map(self):
        """The BIM grid (birs_planner.grid.gridmap.GridMap)."""
        raise NotImplementedError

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
        navigation}] and "reservations" [{link, robot}] (the server fills [] when absent)."""
        raise NotImplementedError

    def export(self):
        """Export the findings for the BIM team (the planner's export service); returns
        (message, [absolute paths of the files written])."""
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


#: RGB of map cells: free, unknown, and occupied cells by material class.
FREE_RGB, UNKNOWN_RGB = (250, 250, 247), (205, 205, 205)
CLASS_RGB = {"concrete": (60, 60, 60), "drywall": (140, 110, 80), "glass": (0, 170, 220), "door": (190, 150, 60),
             "furniture": (150, 150, 170), "other": (100, 100, 100), "free": (40, 40, 40)}


def _cell_codes(occupancy, classes):
    """Per-cell picture code: 0 free, 1 unknown, 2 + class id occupied. A larger code is drawn
    over a smaller one when cells are merged into one pixel (a wall stays visible when shrunk)."""
    codes = np.where(occupancy >= 50, classes.astype(np.uint16) + 2, 0).astype(np.uint16)
    codes[occupancy < 0] = 1
    return codes


def _palette(grid):
    """RGB of each picture code."""
    return np.array([FREE_RGB, UNKNOWN_RGB] + [CLASS_RGB.get(n, CLASS_RGB["other"]) for n in grid.class_names]
                    + [CLASS_RGB["other"]] * 256, dtype=np.uint8)


def map_image(grid, rows=None, cols=None, scale=1):
    """(H, W, 3) uint8 picture of a GridMap (or of the ``rows`` x ``cols`` slices of it), north
    up (row 0 = largest y). ``scale`` > 1 shrinks it: each pixel shows ``scale`` x ``scale``
    cells, the most important one (occupied over unknown over free); the far edges are padded
    with free cells to a whole pixel."""
    rows, cols = rows or slice(None), cols or slice(None)
    codes = _cell_codes(grid.occupancy[rows, cols], grid.classes[rows, cols])
    if scale > 1:
        h, w = codes.shape
        hp, wp = -(-h // scale) * scale, -(-w // scale) * scale
        padded = np.zeros((hp, wp), dtype=codes.dtype)
        padded[:h, :w] = codes
        codes = padded.reshape(hp // scale, scale, wp // scale, scale).max(axis=(1, 3))
    return np.ascontiguousarray(_palette(grid)[codes[::-1]])


class MapPictures:
    """The PNG pictures of one grid, encoded on first request and kept: an overview, shrunk to
    OVERVIEW_MAX_PX a side when larger, and full-resolution tiles (row 0 = the grid's south)."""

    def __init__(self, grid, overview_max_px=OVERVIEW_MAX_PX):
        self.grid = grid
        self.scale = max(1, -(-max(grid.width, grid.height) // max(1, int(overview_max_px))))
        self.tile_rows = -(-grid.height // TILE_CELLS)
        self.tile_cols = -(-grid.width // TILE_CELLS)
        self._overview = None
        self._tiles = {}
        self._lock = threading.Lock()

    def meta(self, version):
        """The geometry the page places the pictures with (``version`` names this grid)."""
        g = self.grid
        meta = {"width": g.width, "height": g.height, "resolution": g.resolution, "origin": list(g.origin),
                "image": f"/api/map.png?v={version}",
                "overview": {"scale": self.scale, "width": -(-g.width // self.scale),
                             "height": -(-g.height // self.scale)}, "tiles": None}
        if self.scale > 1:
            meta["tiles"] = {"cells": TILE_CELLS, "rows": self.tile_rows, "cols": self.tile_cols,
                             "url": f"/api/map/tile.png?v={version}"}
        return meta

    def overview_png(self):
        with self._lock:
            if self._overview is None:
                self._overview = encode_png(map_image(self.grid, scale=self.scale))
            return self._overview

    def tile_png(self, row, col):
        """PNG of tile (row, col); RequestError outside the grid."""
        if not (0 <= row < self.tile_rows and 0 <= col < self.tile_cols):
            raise RequestError(f"no map tile ({row}, {col}): rows 0..{self.tile_rows - 1}, "
                               f"cols 0..{self.tile_cols - 1}")
        with self._lock:
            if (row, col) not in self._tiles:
                t = TILE_CELLS
                self._tiles[(row, col)] = encode_png(map_image(
                    self.grid, slice(row * t, (row + 1) * t), slice(col * t, (col + 1) * t)))
            return self._tiles[(row, col)]


def tile_index(query):
    """(row, col) of a tile request's query string; RequestError when missing or not integers."""
    values = urllib.parse.parse_qs(query)
    try:
        return tuple(int(values[k][0]) for k in ("row", "col"))
    except (KeyError, ValueError):
        raise RequestError("a map tile needs integer 'row' and 'col' query parameters") from None


def encode_png(rgb):
    """PNG bytes of an (H, W, 3) uint8 array (stdlib zlib; no imaging library needed)."""
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), rgb.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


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
        pictures = self.pictures()
        return pictures.meta(id(pictures.grid))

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
        return status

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
        server = self
        get_routes = {"/api/building": server.api_building, "/api/map": server.api_map,
                      "/api/weights": server.api_weights, "/api/status": server.api_status}
        post_routes = {"/api/weights": server.api_set_weights, "/api/plan": server.api_plan,
                       "/api/navigate": server.api_navigate, "/api/cancel": server.api_cancel,
                       "/api/export": server.api_export}

        class Handler(http.server.BaseHTTPRequestHandler):
            server_version = "BIRSOperatorGUI/1.0"
            # keep-alive for the page's polling GETs (a new connection per poll doubles the work);
            # an idle connection is closed after 30 s so it does not hold a thread
            protocol_version = "HTTP/1.1"
            timeout = 30

            def log_message(self, fmt, *args):  # quiet: one line per request would flood the ROS log
                pass

            def end_headers(self):
                # no framing by other sites (a hidden "Move Robot" click), no type sniffing
                self.send_header("X-Frame-Options", "DENY")
                self.send_header("Content-Security-Policy", "frame-ancestors 'none'")
                self.send_header("X-Content-Type-Options", "nosniff")
                if self.command != "GET":  # a refused POST's body may be unread: never reuse the connection
                    self.send_header("Connection", "close")
                super().end_headers()

            def send_json(self, status, payload, headers=()):
                data = json.dumps(json_safe(payload), allow_nan=False).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json; charset=utf-8")
                self.send_header("Content-Length", str(len(data)))
                self.send_header("Cache-Control", "no-store")
                for name, value in dict(headers).items():
                    self.send_header(name, value)
                self.end_headers()
                self.wfile.write(data)

            def send_bytes(self, data, content_type, headers=()):
                self.send_response(200)
                self.send_header("Content-Type", content_type)
                self.send_header("Content-Length", str(len(data)))
                headers = dict(headers)
                self.send_header("Cache-Control", headers.pop("Cache-Control", "no-cache"))
                for name, value in headers.items():
                    self.send_header(name, value)
                self.end_headers()
                self.wfile.write(data)

            def refused(self, refusal):
                if refusal.status != 401:
                    server.log(f"refused {self.command} {self.path} from {self.client_address[0]}: {refusal}")
                self.send_json(refusal.status, {"error": str(refusal)}, refusal.headers)

            def admitted(self, api):
                """False (after answering) when the access policy refuses this request."""
                try:
                    server.access.check_host(self.headers)
                    if api:
                        server.access.check_same_origin(self.command, self.headers)
                        server.access.check_token(self.client_address[0], self.headers)
                    return True
                except web_access.Refusal as refusal:
                    self.refused(refusal)
                    return False

            def login(self, url):
                """``/?token=...``: check it, set the cookie and drop the token from the address."""
                token = (urllib.parse.parse_qs(url.query).get("token") or [""])[0]
                try:
                    server.access.check_token(self.client_address[0], self.headers, query_token=token)
                except web_access.Refusal as refusal:
                    return self.refused(refusal)
                self.send_response(303)
                self.send_header("Location", url.path or "/")
                self.send_header("Set-Cookie", server.access.cookie_header(token))
                self.send_header("Content-Length", "0")
                self.end_headers()

            def method_not_allowed(self):
                self.send_json(405, {"error": f"method {self.command} not allowed: GET or POST"}, {"Allow": "GET, POST"})

            do_PUT = do_DELETE = do_PATCH = method_not_allowed

            def do_HEAD(self):  # no body may follow
                self.send_response(405)
                self.send_header("Allow", "GET, POST")
                self.send_header("Content-Length", "0")
                self.end_headers()

            def do_OPTIONS(self):  # a CORS preflight: never granted
                self.send_json(403, {"error": "refused: cross-origin requests are not allowed"})

            def answer(self, call):
                try:
                    self.send_json(200, call())
                except Conflict as exc:
                    self.send_json(409, {"error": str(exc)})
                except RequestError as exc:
                    self.send_json(400, {"error": str(exc)})
                except BackendUnavailable as exc:
                    self.send_json(503, {"error": str(exc)})
                except Exception as exc:  # a bug: log it, answer without the traceback
                    server.log(f"{self.command} {self.path}: {exc!r}\n{traceback.format_exc()}")
                    self.send_json(500, {"error": f"internal error: {exc}"})

            def read_body(self):
                try:
                    length = int(self.headers.get("Content-Length", "0"))
                except ValueError:
                    raise RequestError("bad Content-Length") from None
                if length > MAX_BODY_BYTES:
                    raise RequestError(f"request body too large ({length} bytes, at most {MAX_BODY_BYTES})")
                raw = self.rfile.read(length) if length > 0 else b""
                if not raw.strip():
                    return {}
                try:
                    return json.loads(raw.decode("utf-8"))
                except (UnicodeDecodeError, ValueError) as exc:
                    raise RequestError(f"request body is not valid JSON: {exc}") from None
                except RecursionError:
                    raise RequestError("request body is nested too deeply") from None

            def do_GET(self):
                url = urllib.parse.urlsplit(self.path)
                path = url.path
                if not self.admitted(api=path.startswith("/api/")):
                    return
                if "token" in urllib.parse.parse_qs(url.query) and server.access.token_required:
                    return self.login(url)
                if path in get_routes:
                    return self.answer(get_routes[path])
                if path in ("/api/map.png", "/api/map/tile.png"):
                    try:
                        pictures = server.pictures()
                        png = (pictures.overview_png() if path == "/api/map.png"
                               else pictures.tile_png(*tile_index(url.query)))
                        return self.send_bytes(png, "image/png")
                    except RequestError as exc:
                        return self.send_json(400, {"error": str(exc)})
                    except BackendUnavailable as exc:
                        return self.send_json(503, {"error": str(exc)})
                if path.startswith("/api/export/"):
                    try:
                        name, data = server.export_file(path)
                    except RequestError as exc:
                        return self.send_json(404, {"error": str(exc)})
                    kind = EXPORT_TYPES.get(os.path.splitext(name)[1], "application/octet-stream")
                    return self.send_bytes(data, kind, {"Content-Disposition": f'attachment; filename="{name}"',
                                                        "Cache-Control": "no-store"})
                if path.startswith("/api/"):
                    return self.send_json(404 if path not in post_routes else 405,
                                          {"error": f"no such API endpoint: GET {path}"})
                self.serve_static(path)

            def do_POST(self):
                path = urllib.parse.urlsplit(self.path).path
                if not self.admitted(api=True):
                    return
                if path not in post_routes:
                    status = 405 if path in get_routes else 404
                    return self.send_json(status, {"error": f"no such API endpoint: POST {path}"})
                try:
                    body = self.read_body()
                except RequestError as exc:
                    return self.send_json(400, {"error": str(exc)})
                self.answer(lambda: post_routes[path](body))

            def serve_static(self, path):
                rel = urllib.parse.unquote(path).lstrip("/") or "index.html"
                if "\x00" in rel:  # no file name holds one; os.path would raise
                    return self.send_json(404, {"error": "not found: the path holds a NUL byte"})
                full = os.path.realpath(os.path.join(server.web_root, rel))
                # realpath + commonpath refuse "..", encoded "%2e%2e" and symlinks out of the root
                if os.path.commonpath([full, server.web_root]) != server.web_root or not os.path.isfile(full):
                    return self.send_json(404, {"error": f"not found: {path}"})
                with open(full, "rb") as f:
                    data = f.read()
                ext = os.path.splitext(full)[1].lower()
                self.send_bytes(data, CONTENT_TYPES.get(ext) or mimetypes.guess_type(full)[0]
                                or "application/octet-stream")

        return Handler
