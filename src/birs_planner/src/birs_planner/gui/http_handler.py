"""The operator page's HTTP request handler: access checks (birs_planner.gui.web_access), routing
to the server's API, request bodies, JSON and file answers, the static page; the statuses are
listed in birs_planner.gui.operator_gui."""
import http.server
import json
import mimetypes
import os
import traceback
import urllib.parse

from birs_planner.gui import web_access
from birs_planner.gui.api import BackendUnavailable, Conflict, RequestError, json_safe
from birs_planner.gui.map_pictures import tile_index

MAX_BODY_BYTES = 64 * 1024
EXPORT_TYPES = {".bcfzip": "application/zip", ".ifc": "application/x-step", ".json": "application/json",
                ".html": "text/html; charset=utf-8"}
#: Fixed here because mimetypes depends on the host's /etc/mime.types (browsers refuse a
#: stylesheet served with the wrong type).
CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                 ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png",
                 ".ico": "image/x-icon", ".json": "application/json"}


def handler_class(server, get_routes, post_routes):
    """The BaseHTTPRequestHandler class serving ``server`` (an OperatorGuiServer): ``get_routes``
    and ``post_routes`` map an API path to the server's method answering it."""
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
