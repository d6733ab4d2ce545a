"""Who may drive the workbench: only the page's own origin, and off loopback only with a token.

Any page a user has open could otherwise open a websocket to the workbench and drive every
control, save over sessions and start runs: browsers do not apply the same-origin policy to
websockets, they only send an ``Origin`` header. So the opening handshake is checked:

- ``Origin`` must be present and name the server itself: the scheme's host and port equal the
  request's ``Host`` header, and the port is the one the server listens on. When the server is
  bound to loopback, that host must also be a loopback name (``localhost``, ``127.0.0.1``,
  ``[::1]``), which also stops a DNS-rebinding page whose own name points at 127.0.0.1.
- Bound to any other interface, every request (the page, its assets, the websocket) must carry
  the server's random token, as Jupyter does: ``?token=...`` in the URL printed at start, which
  the server turns into an ``HttpOnly``, ``SameSite=Strict`` cookie for the page's later
  requests (viser's page opens its websocket without the query string). ``Authorization:
  token ...`` works for scripts.

viser 1.1 offers no hook for this: it builds its ``websockets`` server inside
``ViserServer()``, passing its own ``process_request`` (which serves the page's files). The
documented ``websockets`` mechanism for checking a handshake is that same ``process_request``
argument, so :func:`guarded_server` wraps ``websockets.asyncio.server.serve`` only while
``ViserServer()`` runs (under a lock), composing the check before viser's function. If viser
ever builds its server another way, the wrapper is never called and :func:`guarded_server`
refuses to start rather than serve unchecked.
"""

from __future__ import annotations

import hmac
import inspect
import ipaddress
import secrets
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from http import HTTPStatus
from http.cookies import SimpleCookie
from urllib.parse import parse_qs, urlsplit

import viser
import websockets.asyncio.server

TOKEN_COOKIE = "clipwright_token"
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
_SERVE_PATCH_LOCK = threading.Lock()


def is_loopback(host: str) -> bool:
    """Whether binding ``host`` keeps the server reachable from this machine only."""
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def _host_port(netloc: str, default_port: int) -> tuple[str, int] | None:
    """``(host, port)`` of ``host[:port]`` (IPv6 in brackets), lower-case; None if malformed."""
    try:
        parts = urlsplit(f"//{netloc}")
        return (parts.hostname or "").lower(), parts.port or default_port
    except ValueError:
        return None


def _single(headers: object, name: str) -> str | None:
    """The one value of header ``name``; None when absent or repeated (then nothing is trusted)."""
    values = headers.get_all(name)
    return values[0] if len(values) == 1 else None


@dataclass
class AccessPolicy:
    """The handshake rules of one server (see the module docstring).

    Attributes:
        host: The interface the server is bound to.
        token: The secret every request must carry, or None (loopback).
        port: The port the server listens on (set once bound).
    """

    host: str
    token: str | None = None
    port: int = 0

    @classmethod
    def for_host(cls, host: str) -> AccessPolicy:
        """Loopback: origin check only. Any other interface: origin check and a fresh token."""
        return cls(host=host, token=None if is_loopback(host) else secrets.token_urlsafe(24))

    @property
    def url_suffix(self) -> str:
        """What the printed URL carries after host and port (the token; empty on loopback)."""
        return "" if self.token is None else f"/?token={self.token}"

    def refusal(self, path: str, headers: object) -> str | None:
        """Why a request is refused, or None when it may proceed.

        Args:
            path: The request target, with its query.
            headers: The request's headers (``websockets.datastructures.Headers``).
        """
        if self.token is not None and not self._has_token(path, headers):
            return "this workbench needs its token: open the URL it printed at start"
        if (_single(headers, "Upgrade") or "").lower() != "websocket":
            return None
        origin, host_header = _single(headers, "Origin"), _single(headers, "Host")
        host = None if host_header is None else _host_port(host_header, 80)
        if origin is None or host is None:
            return "a websocket needs the Origin and Host headers of the workbench's own page"
        parts = urlsplit(origin)
        try:
            origin_host = (parts.hostname or "").lower(), parts.port or 80
        except ValueError:
            origin_host = None
        if parts.scheme not in ("http", "https") or origin_host != host or host[1] != self.port:
            return f"origin {origin!r} is not this workbench's page"
        if is_loopback(self.host) and host[0] not in LOOPBACK_NAMES:
            return f"host {host[0]!r} is not a loopback name of this workbench"
        return None

    def _has_token(self, path: str, headers: object) -> bool:
        given = parse_qs(urlsplit(path).query).get("token", [])
        cookie = SimpleCookie()
        try:
            cookie.load(_single(headers, "Cookie") or "")
        except Exception:  # noqa: BLE001 (a malformed cookie header carries no token)
            cookie = SimpleCookie()
        if TOKEN_COOKIE in cookie:
            given.append(cookie[TOKEN_COOKIE].value)
        scheme, _, value = (_single(headers, "Authorization") or "").partition(" ")
        if scheme.lower() == "token":
            given.append(value.strip())
        return any(hmac.compare_digest(g.encode(), self.token.encode()) for g in given)

    def wrap(self, inner: Callable | None) -> Callable:
        """A ``process_request`` that applies this policy, then ``inner`` (viser's own)."""

        async def process_request(connection: object, request: object) -> object:
            reason = self.refusal(request.path, request.headers)
            if reason is not None:
                return connection.respond(HTTPStatus.FORBIDDEN, f"Clipwright: {reason}\n")
            response = None if inner is None else inner(connection, request)
            if inspect.isawaitable(response):
                response = await response
            if response is not None and self.token is not None:
                response.headers["Set-Cookie"] = (
                    f"{TOKEN_COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return process_request


@contextmanager
def _checked_handshakes(policy: AccessPolicy) -> Iterator[list[bool]]:
    """While active, websocket servers built by ``serve()`` check ``policy`` first."""
    original = websockets.asyncio.server.serve
    used: list[bool] = []

    def serve(*args: object, process_request: Callable | None = None, **kwargs: object) -> object:
        used.append(True)
        return original(*args, process_request=policy.wrap(process_request), **kwargs)

    with _SERVE_PATCH_LOCK:
        websockets.asyncio.server.serve = serve
        try:
            yield used
        finally:
            websockets.asyncio.server.serve = original


def guarded_server(
    host: str, port: int, **viser_kwargs: object
) -> tuple[viser.ViserServer, AccessPolicy]:
    """A ``viser.ViserServer`` (quiet unless told) whose handshakes follow the host's policy.

    Raises:
        RuntimeError: viser did not build its server through ``websockets.asyncio.server.serve``
            (a changed viser): the check could not be installed, so nothing is served.
    """
    policy = AccessPolicy.for_host(host)
    with _checked_handshakes(policy) as used:
        server = viser.ViserServer(host=host, port=port, **{"verbose": False, **viser_kwargs})
    if not used:
        server.stop()
        raise RuntimeError("viser did not build its websocket server through websockets' serve(): "
                           "the origin check cannot be installed, so the workbench will not start")
    policy.port = server.get_port()
    return server, policy
