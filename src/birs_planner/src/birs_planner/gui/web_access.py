"""Who may use the operator page's API (no rospy): a token for non-loopback bindings, same-origin
JSON POSTs on every binding, and a rate limit on wrong tokens.

The page is served on a construction site's Wi-Fi, which anyone on site can join, and it is
opened in a browser where any other web page may send requests to it. So:

* **Token.** When the server listens on anything but loopback (or when a token is configured),
  every ``/api`` request must carry the token: as the ``birs_token`` cookie, which the server
  sets when the page is opened once as ``/?token=...``, or as ``Authorization: Bearer ...`` for
  scripts. Missing or wrong: 401. A client that sends more than ``MAX_FAILURES`` wrong tokens in
  ``FAILURE_WINDOW_S`` gets 429 until the window has passed, without its tokens being checked.
* **Same origin.** A POST must be ``Content-Type: application/json`` (415 otherwise; a plain HTML
  form or a "simple" cross-site fetch cannot send that without a CORS preflight, which this
  server never grants), and its ``Origin``, when the browser sends one, must be this server's
  own ``Host`` (403). ``Sec-Fetch-Site: cross-site`` is refused too (403).
* **DNS rebinding.** On a loopback binding the ``Host`` header must name loopback
  (``localhost``, ``127.0.0.1``, ``[::1]``), or an outside page whose domain resolves to
  127.0.0.1 would count as same-origin (403).

The token file (``TokenStore``) is written atomically with mode 0600, and a later start reuses it,
so a respawned node keeps the tablet's cookie valid. Delete the file (or set ``~token``) to rotate.
"""
import collections
import hmac
import ipaddress
import os
import re
import secrets
import stat
import tempfile
import threading
import time
import urllib.parse

COOKIE_NAME = "birs_token"
MAX_FAILURES = 10
FAILURE_WINDOW_S = 60.0
MIN_TOKEN_LENGTH = 16
TOKEN_PATTERN = re.compile(r"^[A-Za-z0-9_\-.~]+$")  # URL- and cookie-safe without quoting
LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1", "[::1]"}


def is_loopback(host):
    """True when listening on ``host`` serves this machine only."""
    if host.lower() in LOOPBACK_NAMES or host.lower().endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False  # a host name other than localhost: assume it is reachable from outside


def check_token_text(token, what="token"):
    """Raise ValueError unless ``token`` is usable in a URL and a cookie and long enough not to guess."""
    if len(token) < MIN_TOKEN_LENGTH or not TOKEN_PATTERN.match(token):
        raise ValueError(f"{what} must be at least {MIN_TOKEN_LENGTH} characters of A-Z a-z 0-9 _ - . ~")
    return token


def new_token():
    return secrets.token_urlsafe(24)  # 192 random bits


class TokenStore:
    """The token file: read back if it is private and valid, else written atomically (0600)."""

    def __init__(self, path):
        self.path = path

    def load(self):
        """The stored token, or None when the file is absent, unreadable, not private or invalid."""
        try:
            st = os.stat(self.path)
            if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO) or st.st_uid != os.getuid():
                return None  # someone else could have read or planted it: make a new one
            with open(self.path, encoding="ascii") as f:
                return check_token_text(f.read().strip())
        except (OSError, ValueError, UnicodeDecodeError):
            return None

    def save(self, token):
        directory = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(directory, mode=0o700, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".token.", dir=directory)  # mkstemp creates it 0600
        try:
            with os.fdopen(fd, "w", encoding="ascii") as f:
                f.write(token + "\n")
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o600)
            os.replace(tmp, self.path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def token(self, configured=""):
        """``configured`` (validated) if given, else the stored token, else a new one; saved either way."""
        stored = self.load()
        token = check_token_text(configured, "~token") if configured else (stored or new_token())
        if stored != token:
            self.save(token)
        return token


class FailureLimiter:
    """Counts wrong tokens per client address over a sliding window."""

    def __init__(self, max_failures=MAX_FAILURES, window_s=FAILURE_WINDOW_S, clock=time.monotonic):
        self.max_failures, self.window_s, self.clock = max_failures, window_s, clock
        self._failures = collections.defaultdict(collections.deque)
        self._lock = threading.Lock()

    def _recent(self, client):
        times, horizon = self._failures[client], self.clock() - self.window_s
        while times and times[0] <= horizon:
            times.popleft()
        return times

    def retry_after(self, client):
        """Seconds until ``client`` may try again (0 = now)."""
        with self._lock:
            times = self._recent(client)
            if len(times) < self.max_failures:
                if not times:
                    self._failures.pop(client, None)  # keep the table small
                return 0.0
            return max(0.0, times[0] + self.window_s - self.clock())

    def failed(self, client):
        with self._lock:
            self._recent(client).append(self.clock())


class Refusal(Exception):
    """An HTTP status and message for a request that must change nothing."""

    def __init__(self, status, message, headers=()):
        super().__init__(message)
        self.status, self.headers = status, dict(headers)


def header_host(value):
    """(host, port or None) of a Host header or an Origin's netloc, host lower-case."""
    parsed = urllib.parse.urlsplit("//" + (value or "").strip())
    try:
        port = parsed.port
    except ValueError:
        port = -1
    return (parsed.hostname or "").lower(), port


def cookie_token(cookie_header):
    for part in (cookie_header or "").split(";"):
        name, _, value = part.strip().partition("=")
        if name == COOKIE_NAME:
            return value.strip()
    return ""


class AccessPolicy:
    """Decides whether a request may go on; ``check_*`` raise Refusal, else return None."""

    def __init__(self, bind_host, token=None, limiter=None):
        self.loopback_only = is_loopback(bind_host)
        self.token = token
        self.limiter = limiter or FailureLimiter()

    @property
    def token_required(self):
        return self.token is not None

    def check_host(self, headers):
        if self.loopback_only and headers.get("Host") is not None:  # browsers always send one
            host, _ = header_host(headers.get("Host"))
            if host not in LOOPBACK_NAMES:
                raise Refusal(403, f"refused: Host {headers.get('Host')!r} is not this machine "
                                   "(the server listens on loopback)")

    def check_same_origin(self, method, headers):
        if headers.get("Sec-Fetch-Site", "") == "cross-site":
            raise Refusal(403, "refused: cross-site request")
        origin = headers.get("Origin")
        if origin is not None and method != "GET":
            scheme, netloc = urllib.parse.urlsplit(origin)[:2] if origin != "null" else ("", "")
            if scheme not in ("http", "https") or header_host(netloc) != header_host(headers.get("Host")):
                raise Refusal(403, f"refused: cross-origin request from {origin!r}")
        if method == "POST":
            content_type = headers.get("Content-Type", "").split(";")[0].strip().lower()
            if content_type != "application/json":
                raise Refusal(415, f"POST bodies must be Content-Type: application/json, got {content_type!r}")

    def presented_token(self, headers, query_token=""):
        auth = headers.get("Authorization", "")
        if auth.lower().startswith("bearer "):
            return auth[7:].strip()
        return query_token or cookie_token(headers.get("Cookie"))

    def check_token(self, client, headers, query_token=""):
        """Raise 401 (no or wrong token) or 429 (too many wrong tokens from ``client``)."""
        if not self.token_required:
            return
        wait = self.limiter.retry_after(client)
        if wait > 0:
            raise Refusal(429, f"too many wrong tokens from {client}: try again in {wait:.0f} s",
                          {"Retry-After": str(int(wait) + 1)})
        presented = self.presented_token(headers, query_token)
        if presented and hmac.compare_digest(presented.encode(), self.token.encode()):
            return
        if presented:
            self.limiter.failed(client)
        raise Refusal(401, "unauthorized: open the address operator_gui printed (http://HOST:PORT/?token=...), "
                           "or send the token as 'Authorization: Bearer TOKEN'" + ("" if presented else
                                                                                   " (no token sent)"))

    def cookie_header(self, token):
        return f"{COOKIE_NAME}={token}; Path=/; HttpOnly; SameSite=Strict"
