"""Operator page access control (birs_planner.gui.web_access in OperatorGuiServer), no ROS master:
the token on a non-loopback binding (401, cookie login, Bearer), the rate limit on wrong tokens
(429), same-origin JSON POSTs on every binding (403 / 415), DNS rebinding on loopback, and the
token file (0600, reused, rotated when unsafe). Every refused request must leave the backend
untouched."""
import http.client
import json
import os
import stat

import pytest

from birs_planner.gui import operator_gui as gui

from birs_planner.gui import web_access
from test_operator_gui_api import FakeBackend

TOKEN = "test-token-0123456789abcdef"


def call(server, method, path, body=None, headers=None, content_type="application/json"):
    """(status, parsed JSON or raw bytes, response headers) with full control of the headers."""
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    sent = {"Host": f"127.0.0.1:{server.port}"}
    data = None
    if body is not None:
        data = json.dumps(body).encode() if not isinstance(body, bytes) else body
        if content_type:
            sent["Content-Type"] = content_type
    sent.update(headers or {})
    conn.request(method, path, body=data, headers=sent)
    resp = conn.getresponse()
    raw = resp.read()
    conn.close()
    kind = resp.getheader("Content-Type", "")
    return resp.status, (json.loads(raw) if kind.startswith("application/json") else raw), dict(resp.getheaders())


@pytest.fixture
def loopback():
    backend = FakeBackend()
    server = gui.OperatorGuiServer(backend, "127.0.0.1", 0, log=lambda _t: None).start()
    yield backend, server
    server.shutdown()


@pytest.fixture
def lan():
    """Bound to every interface, so the token is required (reached here through 127.0.0.1)."""
    backend = FakeBackend()
    server = gui.OperatorGuiServer(backend, "0.0.0.0", 0, log=lambda _t: None, token=TOKEN).start()
    yield backend, server
    server.shutdown()


# -- every binding: same-origin JSON POSTs --------------------------------------------------------
def test_loopback_needs_no_token(loopback):
    backend, server = loopback
    assert call(server, "GET", "/api/status")[0] == 200
    status, body, _ = call(server, "POST", "/api/navigate", {"room": "W"})
    assert (status, body["message"]) == (200, "driving to W")
    assert backend.calls == [("navigate", "W", False)]


def test_cross_origin_post_is_refused(loopback):
    backend, server = loopback
    status, body, _ = call(server, "POST", "/api/navigate", {"room": "W"}, {"Origin": "http://evil.example"})
    assert status == 403 and "cross-origin request from 'http://evil.example'" in body["error"]
    status, _, _ = call(server, "POST", "/api/navigate", {"room": "W"}, {"Origin": "null"})  # sandboxed frame
    assert status == 403
    status, _, _ = call(server, "POST", "/api/navigate", {"room": "W"},
                        {"Origin": f"http://127.0.0.1:{server.port + 1}"})  # same host, other port
    assert status == 403
    status, _, _ = call(server, "POST", "/api/cancel", {}, {"Sec-Fetch-Site": "cross-site"})
    assert status == 403
    assert backend.calls == []
    status, _, _ = call(server, "POST", "/api/navigate", {"room": "W"}, {"Origin": f"http://127.0.0.1:{server.port}"})
    assert status == 200 and backend.calls == [("navigate", "W", False)]


@pytest.mark.parametrize("content_type", ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data", ""])
def test_post_that_is_not_json_is_refused(loopback, content_type):
    """What an HTML form or a 'simple' cross-site fetch can send without a preflight."""
    backend, server = loopback
    status, body, _ = call(server, "POST", "/api/navigate", {"room": "W"}, content_type=content_type)
    assert status == 415 and "Content-Type: application/json" in body["error"]
    assert backend.calls == []


def test_cors_preflight_is_never_granted(loopback):
    _, server = loopback
    status, _, headers = call(server, "OPTIONS", "/api/navigate",
                              headers={"Origin": "http://evil.example", "Access-Control-Request-Method": "POST"})
    assert status == 403
    assert not any(h.lower().startswith("access-control-allow") for h in headers)


def test_dns_rebinding_host_is_refused_on_loopback(loopback):
    """evil.example resolving to 127.0.0.1 would make its page same-origin: the Host header tells."""
    backend, server = loopback
    for method, path, body in (("GET", "/api/status", None), ("GET", "/", None), ("POST", "/api/cancel", {})):
        status, _, _ = call(server, method, path, body, {"Host": f"evil.example:{server.port}",
                                                         "Origin": f"http://evil.example:{server.port}"})
        assert status == 403, (method, path)
    assert backend.calls == []
    assert call(server, "GET", "/api/status", headers={"Host": f"localhost:{server.port}"})[0] == 200


def test_pages_cannot_be_framed(loopback):
    _, server = loopback
    _, _, headers = call(server, "GET", "/")
    assert headers["X-Frame-Options"] == "DENY" and "frame-ancestors 'none'" in headers["Content-Security-Policy"]


# -- non-loopback: the token --------------------------------------------------------------------------
def test_api_without_token_is_401_and_changes_nothing(lan):
    backend, server = lan
    for method, path, body in (("GET", "/api/status", None), ("GET", "/api/building", None),
                               ("GET", "/api/map.png", None), ("POST", "/api/navigate", {"room": "W"}),
                               ("POST", "/api/weights", {"weights": {}}), ("POST", "/api/cancel", {})):
        status, payload, _ = call(server, method, path, body)
        assert status == 401, (method, path)
        assert "token" in payload["error"]
    assert backend.calls == []
    assert call(server, "GET", "/")[0] == 200  # the page itself holds no data; it says what is missing


def test_bearer_token_and_cookie_are_accepted(lan):
    backend, server = lan
    status, _, _ = call(server, "POST", "/api/navigate", {"room": "W"}, {"Authorization": f"Bearer {TOKEN}"})
    assert status == 200
    status, _, _ = call(server, "GET", "/api/status", headers={"Cookie": f"other=1; birs_token={TOKEN}"})
    assert status == 200
    status, _, _ = call(server, "POST", "/api/navigate", {"room": "W"}, {"Cookie": "birs_token=" + TOKEN[:-1] + "X"})
    assert status == 401
    assert backend.calls == [("navigate", "W", False)]


def test_login_link_sets_a_strict_http_only_cookie(lan):
    _, server = lan
    assert server.login_url("tablet-host").endswith(f":{server.port}/?token={TOKEN}")
    status, _, headers = call(server, "GET", f"/?token={TOKEN}")
    assert status == 303 and headers["Location"] == "/"  # the token leaves the address bar
    cookie = headers["Set-Cookie"]
    assert cookie.startswith(f"birs_token={TOKEN};") and "HttpOnly" in cookie and "SameSite=Strict" in cookie
    status, _, headers = call(server, "GET", "/?token=wrong-token-wrong-token")
    assert status == 401 and "Set-Cookie" not in headers


def test_wrong_tokens_are_rate_limited(lan):
    backend, server = lan
    for _ in range(web_access.MAX_FAILURES):
        assert call(server, "GET", "/api/status", headers={"Authorization": "Bearer guess-guess-guess-1"})[0] == 401
    status, body, headers = call(server, "POST", "/api/navigate", {"room": "W"},
                                 {"Authorization": f"Bearer {TOKEN}"})
    assert status == 429 and "too many wrong tokens" in body["error"]
    assert 0 < int(headers["Retry-After"]) <= web_access.FAILURE_WINDOW_S + 1
    assert backend.calls == []  # while locked out, not even the right token is checked


def test_failure_limiter_forgets_after_its_window():
    now = [0.0]
    limiter = web_access.FailureLimiter(max_failures=3, window_s=10.0, clock=lambda: now[0])
    for t in (0.0, 1.0, 2.0):
        now[0] = t
        assert limiter.retry_after("a") == 0
        limiter.failed("a")
    assert limiter.retry_after("a") == pytest.approx(8.0)
    assert limiter.retry_after("b") == 0  # per client
    now[0] = 10.5  # the first failure left the window
    assert limiter.retry_after("a") == 0


def test_cross_origin_is_refused_before_the_token_is_checked(lan):
    backend, server = lan
    status, _, _ = call(server, "POST", "/api/navigate", {"room": "W"},
                        {"Authorization": f"Bearer {TOKEN}", "Origin": "http://evil.example"})
    assert status == 403 and backend.calls == []


@pytest.mark.parametrize("host, expected", [("127.0.0.1", True), ("localhost", True), ("::1", True),
                                            ("127.0.1.1", True), ("0.0.0.0", False), ("192.168.1.20", False),
                                            ("jackal.local", False)])
def test_loopback_detection(host, expected):
    assert web_access.is_loopback(host) is expected


def test_a_token_is_required_off_loopback_only():
    assert web_access.AccessPolicy("127.0.0.1").token_required is False
    assert web_access.AccessPolicy("0.0.0.0", TOKEN).token_required is True


# -- the token file --------------------------------------------------------------------------------------
def test_token_file_is_private_and_reused(tmp_path):
    path = tmp_path / "ros_home" / "operator_gui.token"
    first = web_access.TokenStore(str(path)).token()
    assert len(first) >= 32 and stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert path.read_text().strip() == first
    assert web_access.TokenStore(str(path)).token() == first  # a respawned node keeps the cookie valid
    assert [p.name for p in path.parent.iterdir()] == ["operator_gui.token"]  # no temp file left


def test_token_file_readable_by_others_is_replaced(tmp_path):
    path = tmp_path / "operator_gui.token"
    path.write_text(TOKEN + "\n")
    os.chmod(path, 0o644)
    token = web_access.TokenStore(str(path)).token()
    assert token != TOKEN and stat.S_IMODE(os.stat(path).st_mode) == 0o600


def test_configured_token_wins_and_is_validated(tmp_path):
    path = tmp_path / "operator_gui.token"
    web_access.TokenStore(str(path)).token()
    assert web_access.TokenStore(str(path)).token(TOKEN) == TOKEN
    assert path.read_text().strip() == TOKEN
    for bad in ("short", "has space in it 12345", "semi;colon;0123456789"):
        with pytest.raises(ValueError, match="at least 16 characters"):
            web_access.TokenStore(str(path)).token(bad)
    with pytest.raises(ValueError, match="token must be at least 16"):
        gui.GuiParams(token="short")
