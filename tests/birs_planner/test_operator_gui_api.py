"""Operator GUI core server (birs_planner.gui.operator_gui) against fake backends, no ROS master:
request validation, 503 when the stack is down, static files, path traversal, storeys and
door-less passages in /api/building; the node's conversion of GetBuilding and its storey-scoped
room lookup; and the page itself in headless Chromium: "stack not running" when every backend
call fails, equipment and changes, every weight labelled, one storey at a time."""
import importlib.machinery
import importlib.util
import json
import math
import os
import pathlib
import socket
import struct
import urllib.error
import urllib.request
import zlib

import numpy as np
import pytest

from birs_planner import bim

from birs_planner.gui import operator_gui as gui
from birs_planner.gui import api as gui_api
from birs_planner.gui import http_handler
from birs_planner.gui import map_pictures
from birs_planner.grid.gridmap import GridMap
from birs_planner.model.weights import Weights

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "out" / "gui"
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"

ROOM_W = {"id": "w-id", "name": "W", "long_name": "CORRIDOR OUEST", "label": "CORRIDOR OUEST", "storey": "0",
          "center": [2.0, 15.0], "area_m2": 113.24, "footprint": [[0, 0], [4, 0], [4, 30], [0, 30]],
          "wall_materials": ["Concrete"], "has_curtain_wall": False, "last_scan": "2026-11-28T00:00:00+00:00",
          "hazard_level": "none", "construction_activity": "", "equipment_ids": []}
ROOM_S1 = dict(ROOM_W, id="s1-id", name="S1", long_name="CORRIDOR SUD 1", label="CORRIDOR SUD 1",
               center=[17.0, 5.5], footprint=[[4, 4], [30, 4], [30, 7], [4, 7]], last_scan="",
               hazard_level="high", construction_activity="Concrete slab pouring")


class FakeBackend(gui_api.Backend):
    """Keeps weights in memory and records every call (a lone robot: the fleet's arguments are
    recorded only when they are not their defaults)."""

    def __init__(self):
        self.stored = Weights()
        self.calls = []

    def now(self):
        return bim.parse_time("2026-12-01")

    def building(self):
        return {"name": "fake", "storeys": ["0"], "active_storey": "0", "rooms": [dict(ROOM_W), dict(ROOM_S1)],
                "doors": [], "passages": [], "equipment": [], "changes": []}

    def semantic_map(self):
        occ = np.zeros((4, 6), np.int8)
        occ[0, :] = 100
        occ[3, 0] = -1
        return GridMap(occ, 0.5, (1.0, 2.0))

    def weights(self):
        return self.stored

    def set_weights(self, weights):
        self.calls.append(("set_weights", weights))
        self.stored = weights
        return "weights saved"

    def plan(self, start, goal, robot=""):
        self.calls.append(("plan", start, goal) + ((robot,) if robot else ()))
        if goal == "Narnia":
            raise gui.RequestError("plan_semantic_path: unknown room 'Narnia'")
        return {"start": start, "goal": goal, "semantic_path": [], "waypoints": [], "total_weight": 1.0,
                "warning": False, "hazard_rooms": [], "avoided_hazards": [], "message": "ok"}

    def navigate(self, room, confirm_hazard, robot="", share_room=False):
        self.calls.append(("navigate", room, confirm_hazard) + ((robot, share_room) if robot or share_room else ()))
        return f"driving to {room}"

    def cancel(self, robot=""):
        self.calls.append(("cancel",) + ((robot,) if robot else ()))
        return "cancel requested"

    def status(self):
        return {"pose": {"x": 1.0, "y": 2.0, "yaw": 0.0}, "pose_error": "", "room": "", "route": [],
                "navigation": {"state": "idle", "seq": 0}, "equipment": [], "changes": [],
                "stack": {"ok": True, "message": ""}}


class DownBackend(gui_api.Backend):
    """The stack is not running: every call fails as the ROS backend does without services."""

    def __getattribute__(self, name):
        if name in ("building", "semantic_map", "weights", "set_weights", "plan", "navigate", "cancel", "status"):
            def unavailable(*_args, **_kwargs):
                raise gui_api.BackendUnavailable(f"stack not running: /birs/{name} unavailable")
            return unavailable
        return object.__getattribute__(self, name)


ACTIVE_STOREY, UPPER_STOREY = "Niveau 0", "Niveau 1"
#: Offices upstairs, over the corridors below (same footprints): only the storey tells them apart.
ROOM_B1 = dict(ROOM_W, id="b1-id", name="B1", long_name="BUREAU 101", label="BUREAU 101", storey=UPPER_STOREY)
ROOM_B2 = dict(ROOM_S1, id="b2-id", name="B2", long_name="BUREAU 102", label="BUREAU 102", storey=UPPER_STOREY,
               hazard_level="none", construction_activity="")
PASSAGE_O1 = {"id": "o1-id", "name": "O1", "kind": "opening", "storey": ACTIVE_STOREY, "center": [4.0, 5.5],
              "normal": [1.0, 0.0], "width": 2.0, "room_a": "w-id", "room_b": "s1-id"}
PASSAGE_V1 = dict(PASSAGE_O1, id="v1-id", name="V1", kind="virtual", storey=UPPER_STOREY, room_a="b1-id",
                  room_b="b2-id")
DOOR = {"center": [2.0, 30.0], "width": 0.9, "back_room_id": "outside", "has_swing": True}


class TwoStoreyBackend(FakeBackend):
    """The corridors on the active storey, offices on the one above; the fake planner refuses a
    goal on another storey as the real one does."""

    def building(self):
        rooms = [dict(ROOM_W, storey=ACTIVE_STOREY), dict(ROOM_S1, storey=ACTIVE_STOREY), dict(ROOM_B1),
                 dict(ROOM_B2)]
        return {"name": "two storeys", "storeys": [ACTIVE_STOREY, UPPER_STOREY], "active_storey": ACTIVE_STOREY,
                "rooms": rooms, "passages": [dict(PASSAGE_O1), dict(PASSAGE_V1)],
                "doors": [dict(DOOR, id="d01-id", name="D01", storey=ACTIVE_STOREY, swing_room_id="w-id"),
                          dict(DOOR, id="d11-id", name="D11", storey=UPPER_STOREY, swing_room_id="b1-id")],
                "equipment": [], "changes": []}

    def plan(self, start, goal, robot=""):
        self.calls.append(("plan", start, goal))
        if goal in ("b1-id", "b2-id"):
            raise gui.RequestError(f"plan_semantic_path: CORRIDOR OUEST is on storey {ACTIVE_STOREY} and "
                                   f"{'BUREAU 101' if goal == 'b1-id' else 'BUREAU 102'} on storey {UPPER_STOREY}: "
                                   "BIRS plans on one storey at a time (a ground robot does not take stairs)")
        steps = [{"kind": "room", "id": "w-id", "name": "CORRIDOR OUEST", "position": [2.0, 15.0], "weight": 26.0},
                 {"kind": "passage", "id": "o1-id", "name": "O1", "position": [4.0, 5.5], "weight": 2.0,
                  "passage_kind": "opening"},
                 {"kind": "room", "id": "s1-id", "name": "CORRIDOR SUD 1", "position": [17.0, 5.5], "weight": 520.0}]
        return {"start": start or "w-id", "goal": goal, "storey": ACTIVE_STOREY, "semantic_path": steps,
                "waypoints": [s["position"] for s in steps], "total_weight": 548.0, "warning": False,
                "hazard_rooms": [], "avoided_hazards": [], "message": "ok"}


def start_server(backend, **kwargs):
    return gui.OperatorGuiServer(backend, "127.0.0.1", 0, log=lambda _text: None, **kwargs).start()


@pytest.fixture
def fake():
    backend = FakeBackend()
    server = start_server(backend)
    yield backend, server
    server.shutdown()


def request(server, method, path, body=None, raw=None):
    """(status, parsed JSON or raw bytes, content type)."""
    data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
    req = urllib.request.Request(f"http://127.0.0.1:{server.port}{path}", data=data, method=method,
                                 headers={"Content-Type": "application/json"} if data is not None else {})
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            status, payload, kind = resp.status, resp.read(), resp.headers.get("Content-Type", "")
    except urllib.error.HTTPError as err:
        status, payload, kind = err.code, err.read(), err.headers.get("Content-Type", "")
    return status, (json.loads(payload) if kind.startswith("application/json") else payload), kind


def all_weights(**changes):
    return {**Weights().to_dict(), **changes}


# -- weights validation --------------------------------------------------------------------------
@pytest.mark.parametrize("value, expected", [
    (-1.0, "door_pull must be a finite number >= 0"),
    ("abc", "door_pull must be a number, got 'abc'"),
    (True, "door_pull must be a number"),
    (None, "door_pull must be a number"),
])
def test_bad_weight_value_is_rejected(fake, value, expected):
    backend, server = fake
    status, body, _ = request(server, "POST", "/api/weights", {"weights": all_weights(door_pull=value)})
    assert status == 400
    assert expected in body["error"]
    assert backend.calls == [] and backend.stored == Weights()


def test_nan_and_infinity_weights_are_rejected(fake):
    backend, server = fake
    for token in ("NaN", "Infinity", "-Infinity"):
        text = json.dumps({"weights": all_weights()}).replace('"hazard_high": 500.0', f'"hazard_high": {token}')
        status, body, _ = request(server, "POST", "/api/weights", raw=text.encode())
        assert status == 400, token
        assert "hazard_high must be a finite number >= 0" in body["error"]
    assert backend.calls == []


def test_missing_unknown_and_misordered_weights_are_rejected(fake):
    backend, server = fake
    values = all_weights()
    del values["scan_old"]
    status, body, _ = request(server, "POST", "/api/weights", {"weights": values})
    assert (status, body["error"]) == (400, "missing weight(s): scan_old")
    status, body, _ = request(server, "POST", "/api/weights", {"weights": all_weights(bogus=1.0)})
    assert status == 400 and "unknown weight(s): bogus" in body["error"]
    status, body, _ = request(server, "POST", "/api/weights", {"weights": all_weights(), "extra": 1})
    assert (status, body["error"]) == (400, "unknown field(s): extra")
    status, body, _ = request(server, "POST", "/api/weights", {"weights": [1, 2]})
    assert status == 400 and "weights must be an object" in body["error"]
    status, body, _ = request(server, "POST", "/api/weights",
                              {"weights": all_weights(scan_recent_below_days=30.0)})
    assert status == 400 and "scan_recent_below_days (30.0) must not exceed scan_old_above_days" in body["error"]
    assert backend.calls == []


def test_valid_weights_are_saved_and_read_back(fake):
    backend, server = fake
    status, body, _ = request(server, "POST", "/api/weights", {"weights": all_weights(door_pull=7)})
    assert status == 200 and body["message"] == "weights saved"
    assert backend.stored.door_pull == 7.0
    status, body, _ = request(server, "GET", "/api/weights")
    assert status == 200 and body["weights"]["door_pull"] == 7.0 and body["names"] == Weights.names()


# -- other endpoints -------------------------------------------------------------------------------
def test_bad_bodies_are_rejected_with_specific_messages(fake):
    backend, server = fake
    cases = [
        ("/api/plan", b"{not json", "request body is not valid JSON"),
        ("/api/plan", b"[1]", "request body must be a JSON object, got list"),
        ("/api/plan", json.dumps({}).encode(), "missing field(s): goal"),
        ("/api/plan", json.dumps({"goal": 3}).encode(), "goal must be a string, got 3"),
        ("/api/plan", json.dumps({"goal": "  "}).encode(), "goal must not be empty"),
        ("/api/plan", json.dumps({"goal": "E", "via": "N"}).encode(), "unknown field(s): via"),
        ("/api/navigate", json.dumps({"room": "E", "confirm_hazard": "yes"}).encode(),
         'confirm_hazard must be true or false, got "yes"'),
        ("/api/cancel", json.dumps({"now": 1}).encode(), "unknown field(s): now"),
    ]
    for path, raw, expected in cases:
        status, body, _ = request(server, "POST", path, raw=raw)
        assert status == 400, (path, raw)
        assert expected in body["error"], (path, raw, body)
    assert backend.calls == []


def test_plan_navigate_cancel_reach_the_backend(fake):
    backend, server = fake
    status, body, _ = request(server, "POST", "/api/plan", {"goal": " E "})
    assert status == 200 and body["total_weight"] == 1.0
    status, body, _ = request(server, "POST", "/api/plan", {"start": "W", "goal": "Narnia"})
    assert (status, body["error"]) == (400, "plan_semantic_path: unknown room 'Narnia'")
    assert request(server, "POST", "/api/navigate", {"room": "S1", "confirm_hazard": True})[0] == 200
    assert request(server, "POST", "/api/cancel", {})[0] == 200
    assert backend.calls == [("plan", "", "E"), ("plan", "W", "Narnia"), ("navigate", "S1", True), ("cancel",)]


def test_building_carries_storeys_active_storey_and_passages():
    server = start_server(TwoStoreyBackend())
    try:
        status, body, _ = request(server, "GET", "/api/building")
    finally:
        server.shutdown()
    assert status == 200
    assert body["storeys"] == [ACTIVE_STOREY, UPPER_STOREY] and body["active_storey"] == ACTIVE_STOREY
    assert {r["name"]: r["storey"] for r in body["rooms"]} == {"W": ACTIVE_STOREY, "S1": ACTIVE_STOREY,
                                                               "B1": UPPER_STOREY, "B2": UPPER_STOREY}
    assert {r["name"]: r["scan_age_days"] for r in body["rooms"]} == {"W": 3.0, "S1": None, "B1": 3.0, "B2": None}
    assert body["passages"] == [PASSAGE_O1, PASSAGE_V1]
    assert {d["name"]: d["storey"] for d in body["doors"]} == {"D01": ACTIVE_STOREY, "D11": UPPER_STOREY}


def test_building_gets_scan_ages(fake):
    _, server = fake
    status, body, _ = request(server, "GET", "/api/building")
    assert status == 200 and body["now"].startswith("2026-12-01")
    ages = {r["name"]: r["scan_age_days"] for r in body["rooms"]}
    assert ages == {"W": 3.0, "S1": None}


def test_map_png_is_a_north_up_picture(fake):
    _, server = fake
    status, meta, _ = request(server, "GET", "/api/map")
    assert status == 200 and (meta["width"], meta["height"], meta["resolution"], meta["origin"]) == (6, 4, 0.5, [1.0, 2.0])
    status, png, kind = request(server, "GET", meta["image"])
    assert status == 200 and kind == "image/png" and png.startswith(b"\x89PNG\r\n\x1a\n")
    w, h = struct.unpack(">II", png[16:24])
    assert (w, h) == (6, 4)
    idat = png[png.index(b"IDAT") + 4:png.index(b"IEND") - 8]
    rows = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(4, 1 + 6 * 3)[:, 1:].reshape(4, 6, 3)
    assert tuple(rows[3, 0]) == map_pictures.CLASS_RGB["free"]  # grid row 0 (occupied, south) is the bottom row
    assert tuple(rows[0, 0]) == map_pictures.UNKNOWN_RGB and tuple(rows[1, 1]) == map_pictures.FREE_RGB


def decode_png(png):
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    w, h = struct.unpack(">II", png[16:24])
    idat = png[png.index(b"IDAT") + 4:png.index(b"IEND") - 8]
    return np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + w * 3)[:, 1:].reshape(h, w, 3)


class LargeMapBackend(FakeBackend):
    """A 130 x 70 cell grid: a wall along column 100, one occupied cell at (col 3, row 5)."""

    def __init__(self):
        super().__init__()
        occ = np.zeros((70, 130), np.int8)
        occ[:, 100] = 100
        occ[5, 3] = 100
        occ[60:, :10] = -1
        self.grid = GridMap(occ, 0.1, (-2.0, 1.0))

    def semantic_map(self):
        return self.grid


def test_a_large_map_gets_a_shrunk_overview_that_keeps_thin_walls_and_full_resolution_tiles():
    backend = LargeMapBackend()
    server = start_server(backend, overview_max_px=32)
    try:
        status, meta, _ = request(server, "GET", "/api/map")
        assert status == 200
        assert meta["overview"] == {"scale": 5, "width": 26, "height": 14}  # ceil(130 / 32) = 5 cells a pixel
        assert meta["tiles"] == {"cells": map_pictures.TILE_CELLS, "rows": 1, "cols": 1, "url": meta["tiles"]["url"]}
        overview = decode_png(request(server, "GET", meta["image"])[1])
        assert overview.shape == (14, 26, 3)
        occupied = tuple(map_pictures.CLASS_RGB["free"])  # occupied cells of class 0 ("free") are drawn dark
        assert all(tuple(overview[r, 20]) == occupied for r in range(14))  # the 1-cell wall, 5x shrunk
        assert tuple(overview[13 - 1, 0]) == occupied  # the single cell (row 5 -> pixel row 1 from the south)
        assert tuple(overview[0, 0]) == map_pictures.UNKNOWN_RGB and tuple(overview[0, 5]) == map_pictures.FREE_RGB
        status, tile, kind = request(server, "GET", meta["tiles"]["url"] + "&row=0&col=0")
        assert status == 200 and kind == "image/png"
        full = decode_png(tile)
        np.testing.assert_array_equal(full, map_pictures.map_image(backend.grid))
        assert full.shape == (70, 130, 3) and tuple(full[69 - 5, 3]) == occupied
        for query, why in (("&row=1&col=0", "no map tile (1, 0)"), ("&row=x&col=0", "integer 'row' and 'col'"),
                           ("", "integer 'row' and 'col'")):
            status, body, _ = request(server, "GET", meta["tiles"]["url"] + query)
            assert status == 400 and why in body["error"], query
    finally:
        server.shutdown()


def test_tiles_cover_the_grid_edge_to_edge():
    occ = np.random.default_rng(3).choice(np.array([0, 100, -1], np.int8), size=(1100, 600))
    grid = GridMap(occ, 0.05, (0.0, 0.0))
    pictures = gui.MapPictures(grid, overview_max_px=256)
    assert (pictures.tile_rows, pictures.tile_cols, pictures.scale) == (3, 2, 5)
    whole = map_pictures.map_image(grid)
    for row in range(3):
        for col in range(2):
            tile = decode_png(pictures.tile_png(row, col))
            r0, c0 = row * map_pictures.TILE_CELLS, col * map_pictures.TILE_CELLS
            r1, c1 = min(1100, r0 + map_pictures.TILE_CELLS), min(600, c0 + map_pictures.TILE_CELLS)
            # tile (row, col) counts rows from the south; the picture is north up
            np.testing.assert_array_equal(tile, whole[1100 - r1:1100 - r0, c0:c1])
    small = gui.MapPictures(GridMap(occ[:200, :200], 0.05, (0.0, 0.0)))
    assert small.scale == 1 and small.meta("v")["tiles"] is None


def test_unknown_paths_and_methods(fake):
    _, server = fake
    assert request(server, "GET", "/api/nothing")[0] == 404
    assert request(server, "GET", "/api/plan")[0] == 405
    assert request(server, "POST", "/api/status", {})[0] == 405
    status, body, _ = request(server, "POST", "/api/plan", raw=b"x" * (http_handler.MAX_BODY_BYTES + 1))
    assert status == 400 and "too large" in body["error"]


def test_backend_bug_is_a_500_without_traceback():
    class Broken(FakeBackend):
        def status(self):
            raise ZeroDivisionError("division by zero")
    logged = []
    server = gui.OperatorGuiServer(Broken(), "127.0.0.1", 0, log=logged.append).start()
    try:
        status, body, _ = request(server, "GET", "/api/status")
    finally:
        server.shutdown()
    assert (status, body) == (500, {"error": "internal error: division by zero"})
    assert "Traceback" in logged[0]


# -- stack down -------------------------------------------------------------------------------------
def test_every_endpoint_answers_503_when_the_stack_is_down():
    server = start_server(DownBackend())
    try:
        for method, path, body in [("GET", "/api/building", None), ("GET", "/api/map", None),
                                   ("GET", "/api/map.png", None), ("GET", "/api/weights", None),
                                   ("GET", "/api/status", None), ("POST", "/api/plan", {"goal": "E"}),
                                   ("POST", "/api/weights", {"weights": all_weights()}),
                                   ("POST", "/api/navigate", {"room": "E"}), ("POST", "/api/cancel", {})]:
            status, reply, _ = request(server, method, path, body)
            assert status == 503, path
            assert reply["error"].startswith("stack not running: /birs/"), path
    finally:
        server.shutdown()


# -- static files ------------------------------------------------------------------------------------
def test_page_and_assets_are_served_with_their_types(fake):
    _, server = fake
    for path, kind, marker in [("/", "text/html", b'id="destination"'), ("/index.html", "text/html", b"app.js"),
                               ("/app.js", "text/javascript", b"/api/status"), ("/style.css", "text/css", b".modal")]:
        status, body, got = request(server, "GET", path)
        assert status == 200 and got.startswith(kind) and marker in body, path
    page = (pathlib.Path(gui.DEFAULT_WEB_ROOT) / "index.html").read_text()
    assert "http://" not in page.replace('xmlns="http://www.w3.org/2000/svg"', "")  # no CDN: every asset is local


def test_path_traversal_is_refused(tmp_path):
    web = tmp_path / "web"
    web.mkdir()
    (web / "index.html").write_text("<html></html>")
    (tmp_path / "secret.txt").write_text("TOP-SECRET-CONTENT")
    os.symlink(tmp_path / "secret.txt", web / "link.txt")
    server = start_server(FakeBackend(), web_root=str(web))
    try:
        for path in ("/../secret.txt", "/%2e%2e/secret.txt", "/..%2fsecret.txt", "/link.txt", "/%2e%2e%2fsecret.txt",
                     "//etc/passwd", "/%2fetc%2fpasswd", "/%00", "/index.html%00.png"):
            # http.client would normalise nothing, so send the path exactly as given
            with socket.create_connection(("127.0.0.1", server.port), timeout=5) as s:
                s.sendall(f"GET {path} HTTP/1.0\r\n\r\n".encode())
                reply = b"".join(iter(lambda: s.recv(4096), b""))
            assert reply.startswith(b"HTTP/1.1 404"), (path, reply[:40])
            assert b"TOP-SECRET-CONTENT" not in reply and b"root:" not in reply, path
        assert request(server, "GET", "/")[0] == 200
    finally:
        server.shutdown()


# -- parameters -----------------------------------------------------------------------------------------
def test_gui_params_are_validated():
    assert gui.GuiParams().port == 8080
    for kwargs, expected in [({"port": 70000}, "port must be an integer in 0..65535"),
                             ({"host": " "}, "host must not be empty"),
                             ({"service_timeout": 0.0}, "service_timeout must be a number > 0"),
                             ({"service_timeout": math.nan}, "service_timeout must be a number > 0"),
                             ({"now": "yesterday"}, "now: expected an ISO 8601 date"),
                             ({"web_root": "/nonexistent"}, "has no index.html")]:
        with pytest.raises(ValueError, match=expected.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
            gui.GuiParams(**kwargs)


def test_non_finite_numbers_from_the_stack_become_null():
    class NanPose(FakeBackend):
        def status(self):
            s = super().status()
            s["pose"] = {"x": math.nan, "y": math.inf, "yaw": 0.0}
            return s
    server = start_server(NanPose())
    try:
        status, body, _ = request(server, "GET", "/api/status")
    finally:
        server.shutdown()
    assert status == 200 and body["pose"] == {"x": None, "y": None, "yaw": 0.0}


# -- the node's side: GetBuilding -> the page's building and the model its room lookups use ------------------
def two_storey_get_building():
    """A birs_msgs/GetBuilding response: W on the active storey, B1 above it (same footprint), and an
    opening between W and S1."""
    pytest.importorskip("rospy", reason="the node needs rospy (run pytest through tools/with_ros.sh)")
    from geometry_msgs.msg import Point, Point32, Polygon, Vector3
    from birs_msgs.msg import Door, Passage, Room
    from birs_msgs.srv import GetBuildingResponse

    def room(spec):
        return Room(id=spec["id"], name=spec["name"], long_name=spec["long_name"], storey=spec["storey"],
                    center=Point(*spec["center"], 0.0), area_m2=spec["area_m2"],
                    footprint=Polygon([Point32(x, y, 0.0) for x, y in spec["footprint"]]),
                    wall_materials=spec["wall_materials"], last_scan=spec["last_scan"],
                    hazard_level=spec["hazard_level"], construction_activity=spec["construction_activity"])
    return GetBuildingResponse(
        success=True, name="two storeys", storeys=[ACTIVE_STOREY, UPPER_STOREY], active_storey=ACTIVE_STOREY,
        rooms=[room(dict(ROOM_W, storey=ACTIVE_STOREY)), room(dict(ROOM_S1, storey=ACTIVE_STOREY)), room(ROOM_B1)],
        doors=[Door(id="d01-id", name="D01", storey=ACTIVE_STOREY, center=Point(2.0, 30.0, 0.0), width=0.9,
                    back_room_id="outside", swing_room_id="w-id", has_swing=True)],
        # "opening", not Passage.OPENING: in a .msg, a string constant's trailing comment is part of its value
        passages=[Passage(id="o1-id", name="O1", kind="opening", storey=ACTIVE_STOREY,
                          center=Point(4.0, 5.5, 0.0), normal=Vector3(1.0, 0.0, 0.0), width=2.0,
                          room_a_id="w-id", room_b_id="s1-id")])


def load_node():
    """The operator_gui node script as a module (rospy is imported, no node is started)."""
    path = str(ROOT / "src/birs_planner/nodes/operator_gui")
    loader = importlib.machinery.SourceFileLoader("operator_gui_node", path)
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
    loader.exec_module(module)
    return module


def test_node_building_has_storeys_and_passages():
    response = two_storey_get_building()
    b = load_node().building_to_json(response)
    assert b["storeys"] == [ACTIVE_STOREY, UPPER_STOREY] and b["active_storey"] == ACTIVE_STOREY
    assert [(r["name"], r["storey"]) for r in b["rooms"]] == [("W", ACTIVE_STOREY), ("S1", ACTIVE_STOREY),
                                                               ("B1", UPPER_STOREY)]
    assert b["passages"] == [PASSAGE_O1]
    assert b["doors"] == [dict(DOOR, id="d01-id", name="D01", storey=ACTIVE_STOREY, swing_room_id="w-id")]


def test_robot_room_is_looked_up_on_the_active_storey():
    """What the node does for the robot's room: Building.room_at on the active storey of the model
    built from GetBuilding; the office above the corridor never matches."""
    from birs_planner.ros import convert as ros_convert
    building, active = ros_convert.building_from_get_building(two_storey_get_building())
    assert active == ACTIVE_STOREY
    assert building.room_at(2.0, 15.0, active).name == "W"
    assert building.room_at(2.0, 15.0, UPPER_STOREY).name == "B1"
    assert building.room_at(10.0, 5.0, active).name == "S1"
    assert building.room_at(10.0, 5.0, UPPER_STOREY) is None
    assert building.room_at(40.0, 40.0, active) is None


# -- the page in a real browser, stack down --------------------------------------------------------------
def chromium_driver():
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.path.exists(p)]
    try:
        from selenium import webdriver
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        pytest.skip(f"headless browser test needs {', '.join(missing)} (apt-get install chromium chromium-driver "
                    "python3-selenium; `make setup` does it)")
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,900"):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def test_page_says_stack_not_running():
    driver = chromium_driver()
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait
    server = start_server(DownBackend())
    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 15)
        wait.until(EC.text_to_be_present_in_element((By.ID, "message"), "stack not running"))
        assert driver.find_element(By.ID, "message").is_displayed()
        assert "stack not running: /birs/" in driver.find_element(By.ID, "message").text
        wait.until(EC.text_to_be_present_in_element((By.ID, "stack-state"), "stack not running"))
        assert driver.find_element(By.ID, "destination").find_elements(By.TAG_NAME, "option") == []
        OUT.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(OUT / "stack_not_running.png"))
    finally:
        driver.quit()
        server.shutdown()
    assert (OUT / "stack_not_running.png").stat().st_size > 0


def test_page_draws_equipment_changes_and_pose():
    class Busy(FakeBackend):
        def building(self):
            b = super().building()
            b["rooms"][0]["equipment_ids"] = ["id34"]
            b["equipment"] = [{"id": "id34", "name": "drill", "room_id": "w-id", "position": [2.0, 20.0],
                               "source": "uwb", "n_ranges": 70, "quality": "good", "sd_m": 0.04}]
            return b

        def status(self):
            s = super().status()
            s["pose"] = {"x": 2.0, "y": 10.0, "yaw": math.pi / 2}
            s["room"] = "CORRIDOR OUEST"
            s["changes"] = [{"id": "chg1", "kind": "new_obstacle", "center": [10.0, 5.5], "size": [1.0, 1.0],
                             "room_id": "s1-id", "cells": 400}]
            return s

    driver = chromium_driver()
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select, WebDriverWait
    server = start_server(Busy())
    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 15)
        # the map (with equipment), the status (pose, changes) and the robot marker arrive in
        # separate requests: wait for all of them
        wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "[data-change-id='chg1']")
                   and d.find_elements(By.CSS_SELECTOR, "[data-equipment-id='id34']")
                   and d.find_elements(By.ID, "robot-marker"))
        assert driver.find_element(By.ID, "pose").text == "x 2.00 m, y 10.00 m, heading 90°"
        assert driver.find_element(By.ID, "robot-room").text == "CORRIDOR OUEST"
        marker = driver.find_element(By.ID, "robot-marker").get_attribute("transform")
        assert marker.startswith("translate(2 ") and "rotate(-90)" in marker  # north is up on the page
        Select(driver.find_element(By.ID, "destination")).select_by_visible_text("CORRIDOR OUEST (W)")
        assert driver.find_element(By.ID, "attr-equipment").text == "id34 (drill, good ±0.04 m, 70 ranges)"
        assert driver.find_element(By.ID, "attr-last-scan").text == "2026-11-28 (3 days ago)"
        Select(driver.find_element(By.ID, "destination")).select_by_visible_text("CORRIDOR SUD 1 (S1)")
        assert driver.find_element(By.ID, "attr-last-scan").text == "never scanned"
        assert driver.find_element(By.ID, "attr-hazard").text == "high"
        assert len(driver.find_elements(By.CSS_SELECTOR, ".hazard-overlay")) == 1
        OUT.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(OUT / "fake_equipment_changes.png"))
    finally:
        driver.quit()
        server.shutdown()


def test_node_help_needs_no_master():
    pytest.importorskip("rospy", reason="the node needs rospy (run pytest through tools/with_ros.sh)")
    from conftest import run_file
    r = run_file(ROOT / "src/birs_planner/nodes/operator_gui", "--help", timeout=60)
    assert r.returncode == 0, r.stderr
    assert "operator_gui" in r.stdout and "~port" in r.stdout


def test_page_shows_and_saves_every_weight_with_a_label():
    driver = chromium_driver()
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    backend = FakeBackend()
    server = start_server(backend)
    try:
        driver.get(server.url)
        WebDriverWait(driver, 15).until(lambda d: d.find_elements(By.ID, "weight-w_opening"))
        for name in Weights.names():
            label = driver.find_element(By.CSS_SELECTOR, f"label[for='weight-{name}']")
            assert label.text and label.text != name, f"weight {name} has no label on the page"
        field = driver.find_element(By.ID, "weight-w_opening")
        assert driver.find_element(By.CSS_SELECTOR, "label[for='weight-w_opening']").text == "door-less passage"
        assert field.find_element(By.XPATH, "ancestor::fieldset/legend").text == "Doors and passages (W_E)"
        assert field.get_attribute("value") == "2"
        field.clear()
        field.send_keys("3.5")
        driver.find_element(By.ID, "save-weights").click()
        WebDriverWait(driver, 10).until(lambda d: "weights saved" in d.find_element(By.ID, "message").text)
    finally:
        driver.quit()
        server.shutdown()
    assert backend.stored == Weights(w_opening=3.5)


def test_page_shows_one_storey_at_a_time():
    driver = chromium_driver()
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select, WebDriverWait
    backend = TwoStoreyBackend()
    server = start_server(backend)

    def ids(selector, attribute):
        return {e.get_attribute(attribute) for e in driver.find_elements(By.CSS_SELECTOR, selector)}

    def destinations():
        return [o.text for o in Select(driver.find_element(By.ID, "destination")).options]

    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 15)
        wait.until(lambda d: destinations() and d.find_elements(By.ID, "map-image")
                   and d.find_elements(By.ID, "robot-marker"))
        storey = Select(driver.find_element(By.ID, "storey"))
        assert [o.get_attribute("value") for o in storey.options] == [ACTIVE_STOREY, UPPER_STOREY]
        assert storey.first_selected_option.get_attribute("value") == ACTIVE_STOREY, "starts on the robot's storey"
        assert destinations() == ["CORRIDOR OUEST (W)", "CORRIDOR SUD 1 (S1)"]
        assert ids("#rooms-layer .room", "data-room-id") == {"w-id", "s1-id"}
        assert ids("#links-layer .passage-line", "data-passage-id") == {"o1-id"}
        assert ids("#links-layer .door-mark", "data-door-id") == {"d01-id"}
        line = driver.find_element(By.CSS_SELECTOR, "[data-passage-id='o1-id']")
        # across the passage's 2 m width: normal (1, 0) at (4, 5.5), so a north-south line at x = 4
        assert [float(line.get_attribute(a)) for a in ("x1", "x2")] == [4.0, 4.0]
        assert abs(float(line.get_attribute("y1")) - float(line.get_attribute("y2"))) == pytest.approx(2.0)
        assert not driver.find_element(By.ID, "storey-note").is_displayed()

        Select(driver.find_element(By.ID, "destination")).select_by_visible_text("CORRIDOR SUD 1 (S1)")
        driver.find_element(By.ID, "plan").click()
        wait.until(lambda d: d.find_elements(By.ID, "route-line"))
        assert driver.find_element(By.ID, "route-text").text == "CORRIDOR OUEST → O1 (opening) → CORRIDOR SUD 1"
        assert ids("#route-layer .route-passage", "data-passage-id") == {"o1-id"}

        storey.select_by_value(UPPER_STOREY)
        wait.until(lambda d: destinations() == ["BUREAU 101 (B1)", "BUREAU 102 (B2)"])
        assert ids("#rooms-layer .room", "data-room-id") == {"b1-id", "b2-id"}
        assert ids("#links-layer .passage-line", "data-passage-id") == {"v1-id"}
        assert ids("#links-layer .door-mark", "data-door-id") == {"d11-id"}
        note = driver.find_element(By.ID, "storey-note")
        assert note.is_displayed()
        assert note.text == (f"Storey {UPPER_STOREY}: outlines only — the robot and its map are on storey "
                             f"{ACTIVE_STOREY}")
        # the grid, the robot and the route are of the active storey: not drawn over the offices
        assert not driver.find_elements(By.ID, "map-image")
        assert not driver.find_elements(By.ID, "robot-marker")
        assert not driver.find_elements(By.ID, "route-line")
        assert [o.text for o in Select(driver.find_element(By.ID, "start-room")).options] == [
            "the robot's room", "BUREAU 101 (B1)", "BUREAU 102 (B2)"]

        Select(driver.find_element(By.ID, "destination")).select_by_visible_text("BUREAU 101 (B1)")
        assert driver.find_element(By.ID, "attr-name").text == "BUREAU 101 (B1)"
        driver.find_element(By.ID, "move").click()
        wait.until(lambda d: "on storey Niveau 1" in d.find_element(By.ID, "message").text)
        assert driver.find_element(By.ID, "message").text == (
            f"plan_semantic_path: CORRIDOR OUEST is on storey {ACTIVE_STOREY} and BUREAU 101 on storey "
            f"{UPPER_STOREY}: BIRS plans on one storey at a time (a ground robot does not take stairs)")
        assert ("navigate", "b1-id", False) not in backend.calls, "a refused plan sends no goal"
        OUT.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(OUT / "fake_other_storey.png"))

        storey.select_by_value(ACTIVE_STOREY)
        wait.until(lambda d: d.find_elements(By.ID, "map-image") and d.find_elements(By.ID, "robot-marker"))
        assert destinations() == ["CORRIDOR OUEST (W)", "CORRIDOR SUD 1 (S1)"]
        assert not driver.find_element(By.ID, "storey-note").is_displayed()
        assert driver.find_elements(By.ID, "route-line"), "the route on the active storey shows again"
    finally:
        driver.quit()
        server.shutdown()
    assert backend.calls == [("plan", "", "s1-id"), ("plan", "", "b1-id")]


def test_json_nested_beyond_the_parser_is_a_bad_request(fake):
    """Found by the GUI fuzz: json.loads raises RecursionError, not ValueError, on deep nesting."""
    backend, server = fake
    status, body, _ = request(server, "POST", "/api/plan", raw=b"[" * 30000 + b"]" * 30000)
    assert (status, body["error"]) == (400, "request body is nested too deeply")
    assert backend.calls == []


@pytest.mark.parametrize("method", ["PUT", "DELETE", "PATCH"])
def test_other_methods_are_not_allowed(fake, method):
    backend, server = fake
    status, body, _ = request(server, method, "/api/weights", {"weights": {}})
    assert status == 405 and "not allowed" in body["error"]
    assert backend.calls == []


def test_polling_reuses_one_connection_and_a_post_closes_its_own(fake):
    import http.client
    _, server = fake
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=5)
    for _ in range(3):
        conn.request("GET", "/api/status")
        response = conn.getresponse()
        assert response.status == 200 and json.loads(response.read())["navigation"]["state"] == "idle"
        assert response.getheader("Connection") is None  # kept alive
    port_in_use = conn.sock.getsockname()
    conn.request("GET", "/api/status")
    conn.getresponse().read()
    assert conn.sock.getsockname() == port_in_use  # the same TCP connection answered all four
    # a POST refused before its body is read must not leave that body to be parsed as a request
    conn.request("POST", "/api/navigate", body=b"room=W", headers={"Content-Type": "text/plain"})
    response = conn.getresponse()
    response.read()
    assert response.status == 415 and response.getheader("Connection") == "close"
    conn.close()


def test_export_gives_download_links_to_the_files_the_stack_wrote_and_nothing_else(tmp_path):
    class Exporting(FakeBackend):
        def export(self):
            self.calls.append(("export",))
            bcf, ifc = tmp_path / "findings.bcfzip", tmp_path / "as_found.ifc"
            bcf.write_bytes(b"PK\x03\x04 a bcf")
            ifc.write_text("ISO-10303-21;")
            return "wrote findings.bcfzip\nwrote as_found.ifc", [str(bcf), str(ifc)]
    backend = Exporting()
    server = start_server(backend)
    try:
        status, r, _ = request(server, "POST", "/api/export", {})
        assert status == 200 and backend.calls == [("export",)]
        assert [f["name"] for f in r["files"]] == ["as_found.ifc", "findings.bcfzip"]
        bcf_url = next(f["url"] for f in r["files"] if f["name"] == "findings.bcfzip")
        status, data, kind = request(server, "GET", bcf_url)
        assert (status, data, kind) == (200, b"PK\x03\x04 a bcf", "application/zip")
        with urllib.request.urlopen(f"http://127.0.0.1:{server.port}{bcf_url}", timeout=10) as resp:
            assert resp.headers["Content-Disposition"] == 'attachment; filename="findings.bcfzip"'
        # the URL is a capability of this export: another id, another name or a path is refused
        export_id = bcf_url.split("/")[3]
        (tmp_path / "secret.txt").write_text("no")
        for bad in (f"/api/export/{'0' * 32}/findings.bcfzip", f"/api/export/{export_id}/secret.txt",
                    f"/api/export/{export_id}/..%2Fsecret.txt", f"/api/export/{export_id}/findings.bcfzip/x"):
            status, body, _ = request(server, "GET", bad)
            assert status == 404 and "no such export file" in body["error"], bad
        assert request(server, "POST", "/api/export", {"name": "x"})[0] == 400  # no fields expected
    finally:
        server.shutdown()


def test_export_refused_by_the_stack_is_a_400_with_its_reason():
    class Refusing(FakeBackend):
        def export(self):
            raise gui.RequestError("export: the BCF file /x: directory /x does not exist")
    server = start_server(Refusing())
    try:
        status, body, _ = request(server, "POST", "/api/export", {})
        assert status == 400 and "does not exist" in body["error"]
    finally:
        server.shutdown()
