"""Who may talk to ``frb ui``: a random token per launch, a Host allowlist and an Origin check, all
applied by a Flask ``before_request`` hook before Dash routes a request to any callback.

- The token (``secrets.token_urlsafe``) is printed in the URL (``/?token=...``, as Jupyter does).
  A request carrying it as ``?token=`` gets it back as an HttpOnly, SameSite=Strict cookie; every
  request needs the token, from the query or the cookie (compared with ``hmac.compare_digest``).
- The Host header must name this server: the bound host, localhost, 127.0.0.1 or [::1], with its
  port; a server bound to every address (0.0.0.0, ::) also accepts this machine's name and any
  literal IP address. A page whose DNS name was rebound to 127.0.0.1 sends its own name: refused.
- A state-changing request (anything but GET, HEAD, OPTIONS) whose Origin header is present must
  come from one of those hosts (http://host:port); browsers send Origin with every cross-site POST,
  and another page on the same machine (another port) is same-site, so the cookie alone is not enough.

Anything else gets 403 with a plain-text reason. No Dash import here (Flask's objects only)."""
from __future__ import annotations

import hmac
import ipaddress
import secrets
import socket
from urllib.parse import urlsplit

__all__ = ["new_token", "Guard", "SAFE_METHODS", "WILDCARD_HOSTS"]

#: Methods that change nothing (no Origin check).
SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
#: Bind addresses meaning "every address of this machine".
WILDCARD_HOSTS = ("0.0.0.0", "::", "")


def new_token() -> str:
    """A fresh random token (about 256 bits, URL-safe)."""
    return secrets.token_urlsafe(32)


def split_host(value: str | None) -> tuple[str, int | None] | None:
    """("name", port or None) of a Host header value, lower case, IPv6 without brackets; None if malformed."""
    if not value or any(c in value for c in "/?#@\\ \t\r\n"):
        return None
    try:
        parts = urlsplit("//" + value)
        name, port = parts.hostname, parts.port
    except ValueError:
        return None
    if not name:
        return None
    return name.lower(), port


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


class Guard:
    """The checks of the module docstring for a server bound to ``host``:``port``."""

    def __init__(self, token: str, host: str, port: int):
        if not isinstance(token, str) or len(token) < 16:
            raise ValueError("the token must be a string of at least 16 characters")
        self.token, self.port = token, int(port)
        bound = str(host).strip().strip("[]").lower()
        self.wildcard = bound in WILDCARD_HOSTS
        self.names = {"localhost", "127.0.0.1", "::1"} | ({bound} if not self.wildcard else set())
        if self.wildcard:
            for name in (socket.gethostname(), socket.getfqdn()):
                if name:
                    self.names.add(name.lower())

    @property
    def cookie_name(self) -> str:
        """Per port: cookies are not kept apart by port, two servers must not share one."""
        return f"frb-ui-token-{self.port}"

    def host_allowed(self, value: str | None) -> bool:
        parsed = split_host(value)
        if parsed is None:
            return False
        name, port = parsed
        if (80 if port is None else port) != self.port:
            return False
        return name in self.names or (self.wildcard and _is_ip(name))

    def origin_allowed(self, origin: str) -> bool:
        try:
            parts = urlsplit(origin)
        except ValueError:
            return False
        return parts.scheme == "http" and parts.path in ("", "/") and not parts.query \
            and self.host_allowed(parts.netloc)

    def token_ok(self, candidate) -> bool:
        return isinstance(candidate, str) and bool(candidate) and \
            hmac.compare_digest(candidate.encode("utf-8"), self.token.encode("utf-8"))

    def refusal(self, method: str, host: str | None, origin: str | None, query_token, cookie_token) -> str | None:
        """Why this request is refused (a message), or None to let it through."""
        if not self.host_allowed(host):
            return (f"frb ui: refused: the Host header {host!r} does not name this server "
                    f"(use http://127.0.0.1:{self.port}/)")
        if not (self.token_ok(query_token) or self.token_ok(cookie_token)):
            return ("frb ui: refused: no valid token. Open the address frb ui printed when it started "
                    "(http://...:PORT/?token=...); the page keeps the token in a cookie afterwards.")
        if method.upper() not in SAFE_METHODS and origin is not None and not self.origin_allowed(origin):
            return f"frb ui: refused: a {method} from another site (Origin {origin!r})"
        return None

    def install(self, flask_app) -> None:
        """Run the checks first on every request of ``flask_app`` (403 on refusal); set the cookie and
        a few protective headers on the responses."""
        from flask import Response, g, request

        def check():
            why = self.refusal(request.method, request.headers.get("Host"), request.headers.get("Origin"),
                               request.args.get("token"), request.cookies.get(self.cookie_name))
            if why is not None:
                return Response(why + "\n", status=403, mimetype="text/plain")
            g.frb_ui_set_cookie = self.token_ok(request.args.get("token")) and \
                not self.token_ok(request.cookies.get(self.cookie_name))
            return None

        def finish(response):
            if g.get("frb_ui_set_cookie"):
                response.set_cookie(self.cookie_name, self.token, httponly=True, samesite="Strict", path="/")
            response.headers.setdefault("Referrer-Policy", "no-referrer")
            response.headers.setdefault("X-Frame-Options", "DENY")
            response.headers.setdefault("X-Content-Type-Options", "nosniff")
            return response

        flask_app.before_request_funcs.setdefault(None, []).insert(0, check)
        flask_app.after_request(finish)
