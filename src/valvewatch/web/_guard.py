"""What stands between a client and the dashboard: allowed hosts, users, bounded bodies.

- :class:`HostGuard` refuses a request whose ``Host`` header names no allowed host,
  before anything else looks at it: a page on another site that makes its own name
  resolve to this machine (DNS rebinding) sends its own name as the host, and is
  refused whatever it asks for. The allowed hosts are the loopback names, the address
  the server is bound to (when it is one address) and those the operator adds
  (:func:`allowed_hosts`).
- :class:`Access` says who a request comes from (an ``Authorization`` header:
  ``Bearer TOKEN``, or ``Basic`` name and password or token, checked against
  :class:`~valvewatch._users.Users`) and whether reading needs a user; :class:`AuthGate`
  applies it to every request but the static files, checking at most two credentials it
  has not seen before at a time (a check costs a scrypt hash).
- :func:`read_body` reads a body no longer than its limit while it arrives (a body over
  the limit is refused after at most the limit's bytes, whatever ``Content-Length``
  says) and within a time limit; :func:`json_object` parses it as a flat JSON object,
  refusing a repeated key and any nesting deeper than the body needs.
"""

from __future__ import annotations

import asyncio
import base64
import binascii
import hmac
import ipaddress
import json
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.types import ASGIApp, Receive, Scope, Send

from .._errors import ParameterError
from .._users import Role, User, Users
from ..report import dumps

__all__ = [
    "LOOPBACK_NAMES",
    "Access",
    "AuthGate",
    "HostGuard",
    "allowed_hosts",
    "check_host_name",
    "json_object",
    "read_body",
]

#: The names of this machine every dashboard accepts as its host.
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
_LABEL = re.compile(r"^(?!-)[a-z0-9-]{1,63}(?<!-)$")
#: The deepest nesting a body may have (an action's body is one flat object).
MAX_DEPTH = 2


def check_host_name(name: str, option: str = "allowed_host") -> str:
    """``name`` as a host the dashboard may be reached by: a DNS name or an IP address,
    lower case, without port or scheme; a :class:`ParameterError` naming ``option``."""
    text = name.strip().lower().rstrip(".") if isinstance(name, str) else ""
    try:
        return str(ipaddress.ip_address(text.strip("[]")))
    except ValueError:
        pass
    if not (0 < len(text) <= 253 and all(_LABEL.match(x) for x in text.split("."))):
        raise ParameterError(
            parameter=option,
            expected="a host name or IP address without port or scheme (plant-hmi.example)",
            given=name,
        )
    return text


def allowed_hosts(bind: str, extra: Iterable[str] = ()) -> frozenset[str]:
    """The hosts a dashboard bound to ``bind`` accepts: the loopback names, ``bind``
    itself unless it is a wildcard (``0.0.0.0``, ``::``), and ``extra``."""
    names = set(LOOPBACK_NAMES) | {check_host_name(h) for h in extra}
    try:
        ip = ipaddress.ip_address(bind.strip("[]"))
    except ValueError:
        names.add(check_host_name(bind, "host"))
    else:
        if not ip.is_unspecified:
            names.add(str(ip))
    return frozenset(names)


def host_of(header: str) -> str:
    """The host name of a ``Host`` header (``[::1]:8050`` -> ``::1``), lower case."""
    h = header.strip().lower()
    if h.startswith("["):
        return h[1 : h.find("]")] if "]" in h else h
    if h.count(":") == 1:
        h = h.split(":", 1)[0]
    return h.rstrip(".")


def _header(scope: Scope, name: bytes) -> str | None:
    for k, v in scope.get("headers", ()):
        if k == name:
            return str(v.decode("latin-1"))
    return None


async def _send_error(
    scope: Scope, send: Send, status: int, message: str, extra: list[tuple[bytes, bytes]]
) -> None:
    body = dumps({"error": message, "status": status}, indent=None).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", b"%d" % len(body))]
    await send({"type": "http.response.start", "status": status, "headers": headers + extra})
    await send({"type": "http.response.body", "body": body})


class HostGuard:
    """ASGI middleware: a request whose ``Host`` is not allowed is a 400, unread."""

    def __init__(self, app: ASGIApp, allowed: frozenset[str]) -> None:
        self.app = app
        self.allowed = allowed

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            header = _header(scope, b"host")
            if header is None or host_of(header) not in self.allowed:
                shown = "no Host header" if header is None else f"the host {header[:100]!r}"
                await _send_error(
                    scope,
                    send,
                    400,
                    f"{shown} is not one this dashboard answers to (serve --allowed-host "
                    "NAME adds one)",
                    [(b"connection", b"close")],
                )
                return
        await self.app(scope, receive, send)


@dataclass(frozen=True)
class Access:
    """Who may read and who may act.

    Attributes
    ----------
    users : Users
        The dashboard's users (empty: nobody signs in).
    read_needs_user : bool
        Whether every page and endpoint needs a user (a viewer at least); otherwise
        reading is open and only the actions need an operator (when there are users).
    """

    users: Users
    read_needs_user: bool = False
    #: Headers that named a user, by a keyed digest (never the header itself).
    _known: dict[bytes, User] = field(default_factory=dict, repr=False, compare=False)
    _key: bytes = field(default_factory=lambda: os.urandom(32), repr=False, compare=False)

    def known(self, authorization: str | None) -> User | None:
        """The user of a header that named one before (no hash is computed)."""
        if not authorization:
            return None
        return self._known.get(self._digest(authorization))

    def _digest(self, authorization: str) -> bytes:
        return hmac.new(self._key, authorization.encode("utf-8", "replace"), "sha256").digest()

    @property
    def anyone_may_act(self) -> bool:
        """No users: actions need no one (a loopback dashboard)."""
        return len(self.users) == 0

    def identify(self, authorization: str | None) -> User | None:
        """The user an ``Authorization`` header names (None: it names none).

        Raises
        ------
        HTTPException
            401, if the header is given but names no user of this dashboard.
        """
        if not authorization:
            return None
        scheme, _, value = authorization.strip().partition(" ")
        user = None
        if scheme.lower() == "bearer" and value.strip():
            user = self.users.by_secret(value.strip())
        elif scheme.lower() == "basic":
            try:
                name, sep, secret = base64.b64decode(value, validate=True).decode().partition(":")
            except (binascii.Error, UnicodeDecodeError):
                name, sep, secret = "", "", ""
            user = self.users.authenticate(name, secret) if sep else None
        if user is None:
            raise HTTPException(401, "the credentials name no user of this dashboard")
        if len(self._known) < 10_000:
            self._known[self._digest(authorization)] = user
        return user


class AuthGate:
    """ASGI middleware: puts the request's user in ``scope["state"]["user"]``, and answers
    401 for wrong credentials or, where reading needs a user, for none."""

    def __init__(self, app: ASGIApp, access: Access) -> None:
        self.app = app
        self.access = access
        # credentials not seen before cost a scrypt check each (tens of milliseconds):
        # at most two at a time, so a flood of wrong ones waits here, on the event loop,
        # and neither fills the thread pool nor holds up users already signed in
        self._checking = asyncio.Semaphore(2)

    async def _identify(self, authorization: str | None) -> User | None:
        user = self.access.known(authorization)
        if user is not None or not authorization:
            return user
        async with self._checking:
            return await run_in_threadpool(self.access.identify, authorization)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or str(scope["path"]).startswith("/static/"):
            await self.app(scope, receive, send)
            return
        challenge = [(b"www-authenticate", b'Basic realm="valvewatch", charset="UTF-8"')]
        ask = challenge if self.access.read_needs_user else []
        try:
            user = await self._identify(_header(scope, b"authorization"))
        except HTTPException as exc:
            await _send_error(scope, send, 401, str(exc.detail), ask)
            return
        if user is None and self.access.read_needs_user:
            msg = "this dashboard needs a user: sign in with a name and password or a token"
            await _send_error(scope, send, 401, msg, challenge)
            return
        scope.setdefault("state", {})["user"] = user
        await self.app(scope, receive, send)


def user_of(request: Request) -> User | None:
    """The request's user, as :class:`AuthGate` found it."""
    return getattr(request.state, "user", None)


def may_act(access: Access, user: User | None) -> None:
    """Refuse an action by someone who may not act (401 nobody, 403 a viewer)."""
    if access.anyone_may_act:
        return
    if user is None:
        raise HTTPException(401, "an action needs an operator (Authorization: Bearer TOKEN)")
    if user.role is not Role.OPERATOR:
        raise HTTPException(403, f"{user.name} is a {user.role.value}: only operators may act")


async def read_body(request: Request, limit: int, timeout_s: float) -> bytes:
    """The request's body, refused (413) once it is longer than ``limit`` bytes, and
    (408) when it has not arrived within ``timeout_s``; never more than ``limit`` bytes
    (plus one chunk) are held."""
    length = request.headers.get("content-length")
    if length is not None:
        if not length.strip().isdigit():
            raise HTTPException(400, f"Content-Length is not a number of bytes: {length[:40]!r}")
        if int(length) > limit:
            raise HTTPException(413, f"an action's body may have at most {limit} bytes")
    chunks: list[bytes] = []
    size = 0
    try:
        async with asyncio.timeout(timeout_s):
            async for chunk in request.stream():
                size += len(chunk)
                if size > limit:
                    raise HTTPException(413, f"an action's body may have at most {limit} bytes")
                chunks.append(chunk)
    except TimeoutError:
        raise HTTPException(408, f"the body did not arrive within {timeout_s:g} s") from None
    return b"".join(chunks)


def _depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON ``text`` (strings skipped)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def _no_repeats(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    seen: dict[str, Any] = {}
    for k, v in pairs:
        if k in seen:
            raise ParameterError(f"the body names the field {k!r} twice")
        seen[k] = v
    return seen


def json_object(raw: bytes) -> dict[str, Any]:
    """``raw`` as a JSON object (empty: ``{}``): UTF-8, at most :data:`MAX_DEPTH` deep,
    no key twice; a :class:`ParameterError` otherwise."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ParameterError("the body is not UTF-8 text") from None
    if not text.strip():
        return {}
    if _depth(text) > MAX_DEPTH:
        raise ParameterError(f"the body is nested deeper than {MAX_DEPTH} levels")
    try:
        body = json.loads(text, object_pairs_hook=_no_repeats)
    except ValueError as exc:
        if isinstance(exc, ParameterError):
            raise
        raise ParameterError("the body is not valid JSON") from None
    if not isinstance(body, dict):
        raise ParameterError("the body must be a JSON object")
    return body
