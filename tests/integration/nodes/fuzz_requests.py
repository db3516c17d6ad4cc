"""Random and wrong-typed requests for the stack's services and the operator GUI's JSON API
(used by robustness_check.py). Every service must answer (success true or false, never a
handler exception), every HTTP request must get a 2xx/4xx/503 answer (never 500, never a
dropped connection)."""
import http.client
import json
import math
import random
import urllib.parse

from birs_msgs.msg import Equipment, MapChange, Weights
from birs_msgs.srv import (MarkVisited, PlanSemanticPath, RegisterEquipment, SetMapChanges, SetRoomAttributes,
                           SetWeights)
from geometry_msgs.msg import Point, Vector3

TEXTS = ("", " ", "\x00", "\u202e💥" * 50, "a" * 20000, "NaN", "../../etc/passwd", "<room/>", "W", "E", "never",
         "2026-13-45", "2026-12-01", "high", "low", "none", "1e999", "'; DROP TABLE rooms; --", "outside", "%s%n")
FLOATS = (math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0, 5e-324, 1e9, -1.0, 2.0, 15.0)


def text(rng):
    return rng.choice(TEXTS) if rng.random() < 0.8 else "".join(chr(rng.randrange(1, 0x3000)) for _ in range(8))


def number(rng):
    return rng.choice(FLOATS) if rng.random() < 0.8 else rng.gauss(0, 100)


def service_cases(rng):
    """(service name, srv class, request kwargs), forever."""
    while True:
        kind = rng.randrange(6)
        if kind == 0:
            yield "/birs/plan_semantic_path", PlanSemanticPath, dict(start=text(rng), goal=text(rng), now=text(rng))
        elif kind == 1:
            yield "/birs/set_room_attributes", SetRoomAttributes, dict(
                room=text(rng), last_scan=text(rng), hazard_level=text(rng), construction_activity=text(rng),
                clear_construction_activity=rng.random() < 0.5)
        elif kind == 2:
            yield "/birs/mark_visited", MarkVisited, dict(rooms=[text(rng) for _ in range(rng.randrange(4))],
                                                          time=text(rng))
        elif kind == 3:
            q = Equipment(id=text(rng), name=text(rng), room_id=text(rng), source=text(rng),
                          position=Point(x=number(rng), y=number(rng), z=number(rng)),
                          covariance_xy=[number(rng) for _ in range(4)], n_ranges=rng.randrange(2 ** 32))
            yield "/birs/register_equipment", RegisterEquipment, dict(equipment=q)
        elif kind == 4:
            w = Weights(**{name: number(rng) for name in Weights.__slots__})
            yield "/birs/set_weights", SetWeights, dict(weights=w)
        else:
            changes = [MapChange(id=text(rng), kind=rng.randrange(256), center=Point(x=number(rng), y=number(rng)),
                                 size=Vector3(x=number(rng), y=number(rng)), room_id=text(rng),
                                 cells=rng.randrange(2 ** 32)) for _ in range(rng.randrange(3))]
            yield "/birs/set_map_changes", SetMapChanges, dict(changes=changes)


def json_value(rng, depth=0):
    kind = rng.randrange(8 if depth < 3 else 5)
    if kind == 0:
        return None
    if kind == 1:
        return rng.random() < 0.5
    if kind == 2:
        return rng.choice([0, -1, 2 ** 70, 1e308, 3.5, -0.0])
    if kind == 3:
        return text(rng)
    if kind == 4:
        return rng.choice(["E", "W", "S1", "", "Narnia"])
    if kind == 5:
        return [json_value(rng, depth + 1) for _ in range(rng.randrange(4))]
    keys = ["room", "goal", "start", "confirm_hazard", "weights", "door_push", text(rng)]
    return {rng.choice(keys): json_value(rng, depth + 1) for _ in range(rng.randrange(4))}


def gui_cases(rng, port):
    """(method, path, body bytes or None, headers), forever. POSTs never carry a room as a string
    under "room", so no case can send the robot anywhere."""
    host = {"Host": f"127.0.0.1:{port}"}
    while True:
        kind = rng.randrange(7)
        if kind == 0:  # wrong-typed fields for each endpoint
            path = rng.choice(["/api/plan", "/api/weights", "/api/cancel"])
            body = json_value(rng)
            yield "POST", path, json.dumps(body).encode(), {**host, "Content-Type": "application/json"}
        elif kind == 1:
            body = {"room": rng.choice([None, 3, [], {}, True, 1e308]), "confirm_hazard": json_value(rng)}
            yield "POST", "/api/navigate", json.dumps(body).encode(), {**host, "Content-Type": "application/json"}
        elif kind == 2:  # not JSON, or nested beyond any parser's recursion limit
            raw = rng.choice([b"\xff\xfe garbage", b"{", b"[" * 30000 + b"]" * 30000, b"{\"a\":" * 12000 + b"1" + b"}" * 12000,
                              b"NaN", b"\"text\"", bytes(rng.randrange(256) for _ in range(64))])
            yield "POST", rng.choice(["/api/plan", "/api/weights", "/api/navigate"]), raw, \
                {**host, "Content-Type": "application/json"}
        elif kind == 3:
            weights = {name: rng.choice([json_value(rng), number(rng) if rng.random() < 0.5 else "x"])
                       for name in Weights.__slots__ if rng.random() < 0.9}
            yield "POST", "/api/weights", json.dumps({"weights": weights}).encode(), \
                {**host, "Content-Type": "application/json"}
        elif kind == 4:  # odd paths and queries
            path = rng.choice(["/api/status", "/api/building", "/api/map", "/api/map.png", "/api/weights", "/",
                               "/app.js", "/api/", "/api/nothing", "/%00", "/..%2f..%2fetc/passwd"])
            query = urllib.parse.quote(text(rng)[:200])
            yield "GET", f"{path}?{query}", None, host
        elif kind == 5:  # lying headers
            yield "POST", "/api/plan", b"{}", {**host, "Content-Type": "application/json",
                                               "Content-Length": rng.choice(["-5", "abc", "99999999999"])}
        else:
            yield rng.choice(["PUT", "DELETE", "PATCH", "OPTIONS", "HEAD"]), "/api/status", None, host


def send_http(port, method, path, body, headers, timeout=20.0):
    """HTTP status, or a string saying how the exchange failed."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        for name, value in headers.items():
            conn.putheader(name, value)
        if "Content-Length" not in headers:
            conn.putheader("Content-Length", str(len(body or b"")))
        conn.endheaders()
        if body and headers.get("Content-Length", str(len(body))) == str(len(body)):
            conn.send(body)
        return conn.getresponse().status
    except (OSError, http.client.HTTPException) as exc:
        return f"{type(exc).__name__}: {exc}"
    finally:
        conn.close()


def rng_for(seed):
    return random.Random(seed)
