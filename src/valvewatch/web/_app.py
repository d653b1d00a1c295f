"""The dashboard's ASGI application (Starlette): pages, JSON endpoints, alarm actions.

Routes::

    GET  /                               the fleet page
    GET  /valves/{name}                  one valve's page
    GET  /loops/{name}                   one loop's page (fleet results of fleet loop-check)
    GET  /alarms                         the alarm list
    GET  /report                         ?since=T&until=T: the shift report (printable)
    GET  /api/valves                     every valve: NE 107 status, alarm, last window
    GET  /api/valves/{name}              one valve: state and alarm history
    GET  /api/valves/{name}/windows      ?since=T&until=T&points=N: min/max-decimated trend
    GET  /api/valves/{name}/trace        ?since=T&until=T&points=N: measured and predicted
                                         position, input and residual, min/max-decimated
    GET  /api/valves/{name}/health       ?since=T&until=T: travel, reversals, time at the
                                         stops, position histogram, signature, and the
                                         residual's trend projection
    GET  /api/loops                      every loop, the most probably sticking first
    GET  /api/loops/{name}               one loop: verdict, each method's evidence, health
    GET  /api/loops/{name}/trace         ?points=N: its OP, PV and SP over the record,
                                         min/max-decimated, and its OP-PV plot's cells
    GET  /api/alarms                     ?all=1 also lists alarms in the normal state
    GET  /api/events                     server-sent events: "change" when the data change
    POST /api/alarms/{name}/{action}     ack, shelve ({"for": "8h"}), unshelve, suppress,
                                         unsuppress; a JSON object body
    GET  /static/...                     the pages' scripts, styles and chart code

Each request passes, in this order: the allowed hosts (:class:`~._guard.HostGuard`), the
user (:class:`~._guard.AuthGate`), then the route. Every bad parameter is a 4xx with a
one-line message (JSON under ``/api/``, a page elsewhere); nothing a request says reaches
a page unescaped.

The data come from a monitor's store or from a fleet results directory; both answer
:class:`~._source.DataSource` and say what they can do in their capabilities, so the
routes do not ask which they have.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import time
from collections.abc import AsyncIterator, Callable, Mapping
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import HTMLResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .._errors import DataError, ParameterError, ValvewatchError
from .._users import User, Users
from ..live import ACTIONS, apply_action, check_valve_name, parse_duration, parse_time
from ..report import dumps
from ._data import EARLIEST, LATEST, MAX_POINTS
from ._events import events_endpoint
from ._fleet_json import FleetJson
from ._fleet_source import open_source
from ._guard import (
    Access,
    AuthGate,
    HostGuard,
    allowed_hosts,
    json_object,
    may_act,
    read_body,
    user_of,
)
from ._pages import PAGES, Page, error_page, render_page
from ._source import DataSource, NotFound
from ._tags import check_tags
from ._watch import EventHub
from ._words import span_text, time_zone

__all__ = ["create_app"]

logger = logging.getLogger(__name__)

STATIC = Path(__file__).parent / "static"
_CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'self'"
)
_HEADERS = [
    (b"content-security-policy", _CSP.encode()),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
]
_REASONS = {400: "Bad request", 401: "Unauthorized", 403: "Forbidden", 404: "Not found"}
_REASONS |= {405: "Method not allowed", 408: "Request timeout", 409: "Conflict"}
_REASONS |= {413: "Request too large", 415: "Unsupported media type", 500: "Internal error"}
_REASONS |= {503: "Store unavailable"}
#: The longest JSON body an action accepts, bytes.
MAX_BODY = 4096
#: The longest an action's body may take to arrive, s (:func:`create_app`'s default).
BODY_TIMEOUT_S = 10.0
#: What a time parameter accepts, in words.
_TIME_EXPECTED = (
    "a date-time in the years 1..9999 (ISO 8601, UTC unless it has an offset) or a "
    "duration ago such as 2h"
)


class _SecurityHeaders:
    """Adds the Content-Security-Policy and related headers to every response."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                message.setdefault("headers", [])
                message["headers"] = list(message["headers"]) + _HEADERS
            await send(message)

        await self.app(scope, receive, send_with_headers)


def _json(obj: Any, status: int = 200) -> Response:
    return Response(dumps(obj, indent=None), status, media_type="application/json")


def _problem(request: Request, status: int, message: str) -> Response:
    if request.url.path.startswith("/api/"):
        return _json({"error": message, "status": status}, status)
    return HTMLResponse(error_page(status, _REASONS.get(status, "Error"), message), status)


async def _on_error(request: Request, exc: Exception) -> Response:
    if isinstance(exc, HTTPException):
        status = exc.status_code
        msg = exc.detail if status != 404 else f"there is no page {request.url.path!r}"
        return _problem(request, status, str(msg))
    if isinstance(exc, NotFound):
        return _problem(request, 404, str(exc))
    if isinstance(exc, ParameterError):
        return _problem(request, 400, str(exc))
    if isinstance(exc, DataError):
        return _problem(request, 503, str(exc))
    if isinstance(exc, ValvewatchError):
        return _problem(request, 400, str(exc))
    logger.exception("dashboard: %s %s failed", request.method, request.url.path)
    return _problem(request, 500, "internal error; the server's log has the details")


def _query(request: Request, allowed: tuple[str, ...]) -> dict[str, str]:
    q = request.query_params
    for k in q.keys():
        if k not in allowed:
            expected = ", ".join(allowed) or "none"
            raise ParameterError(f"unknown query parameter {k!r}; expected: {expected}")
        if len(q.getlist(k)) > 1:
            raise ParameterError(f"query parameter {k!r} given more than once")
    return dict(q)


def _valve(source: DataSource, name: str) -> str:
    check_valve_name(name)
    if not source.has_valve(name):
        raise NotFound(f"{source.capabilities.has} no valve {name!r}")
    return name


def _shown(text: str) -> str:
    """A query value as an error shows it: at most 40 characters of it."""
    return repr(text) if len(text) <= 40 else repr(text[:40]) + "..."


def _int(text: str, name: str, lo: int, hi: int) -> int:
    try:
        v = int(text) if len(text) <= 20 else None
    except ValueError:
        v = None
    if v is None or not lo <= v <= hi:
        expected = f"an integer {lo}..{hi}"
        raise ParameterError(parameter=name, expected=expected, given=text, shown=_shown(text))
    return v


def time_param(text: str, name: str, now: float) -> float:
    """A query's point in time, Unix s, within the years 1..9999 UTC (else a 400 naming
    ``name``)."""
    try:
        t = parse_time(text, now)
    except ParameterError:
        t = None
    except (OverflowError, ValueError):  # a date the calendar cannot hold
        t = None
    if t is None or not (math.isfinite(t) and EARLIEST <= t <= LATEST):
        raise ParameterError(
            parameter=name, expected=_TIME_EXPECTED, given=text, shown=_shown(text)
        )
    return t


def _page_route(page: Page, source: DataSource, settings: Mapping[str, Any]) -> Route:
    def endpoint(request: Request) -> Response:
        q = _query(request, page.query)
        user = user_of(request)
        who = None if user is None else {"name": user.name, "role": user.role.value}
        params = {**q, **request.path_params}
        return HTMLResponse(render_page(page, source, params, settings, who))

    return Route(page.path, endpoint, name=page.key)


def _api_routes(source: DataSource, hub: EventHub, body: FleetJson) -> list[Route]:
    """The JSON endpoints; ``body`` serializes ``/api/valves`` once per change."""

    def api_valves(request: Request) -> Response:
        _query(request, ())
        return Response(body.body(time.time()), media_type="application/json")

    def api_valve(request: Request) -> Response:
        _query(request, ())
        name = _valve(source, request.path_params["name"])
        with source.open() as store:
            return _json(source.valve(store, name))

    def _span(request: Request) -> tuple[str, float | None, float | None, int]:
        """A valve span request's checked ``name, since, until, points``."""
        q = _query(request, ("since", "until", "points"))
        name = _valve(source, request.path_params["name"])
        now = time.time()
        since = time_param(q["since"], "since", now) if "since" in q else None
        until = time_param(q["until"], "until", now) if "until" in q else None
        return name, since, until, _int(q.get("points", "1000"), "points", 1, MAX_POINTS)

    def api_windows(request: Request) -> Response:
        return _json(source.windows(*_span(request)))

    def api_trace(request: Request) -> Response:
        return _json(source.trace(*_span(request)))

    def api_health(request: Request) -> Response:
        q = _query(request, ("since", "until"))
        name = _valve(source, request.path_params["name"])
        now = time.time()
        since = time_param(q["since"], "since", now) if "since" in q else None
        until = time_param(q["until"], "until", now) if "until" in q else None
        return _json(source.health(name, since, until))

    def api_alarms(request: Request) -> Response:
        q = _query(request, ("all",))
        if q.get("all", "0") not in ("0", "1"):
            given = q["all"]
            raise ParameterError(
                parameter="all", expected="0 or 1", given=given, shown=_shown(given)
            )
        rows = source.alarms(include_normal=q.get("all") == "1")
        caps = source.capabilities
        return _json({"alarms": rows, **({} if caps.alarms else {"note": caps.no_alarms})})

    def api_loops(request: Request) -> Response:
        _query(request, ())
        return _json({"loops": source.loops()})

    def api_loop(request: Request) -> Response:
        _query(request, ())
        return _json(source.loop(check_valve_name(request.path_params["name"])))

    def api_loop_trace(request: Request) -> Response:
        q = _query(request, ("points",))
        name = check_valve_name(request.path_params["name"])
        return _json(
            source.loop_trace(name, _int(q.get("points", "1000"), "points", 1, MAX_POINTS))
        )

    return [
        Route("/api/loops", api_loops),
        Route("/api/loops/{name}", api_loop),
        Route("/api/loops/{name}/trace", api_loop_trace),
        Route("/api/valves", api_valves),
        Route("/api/valves/{name}", api_valve),
        Route("/api/valves/{name}/windows", api_windows),
        Route("/api/valves/{name}/trace", api_trace),
        Route("/api/valves/{name}/health", api_health),
        Route("/api/alarms", api_alarms),
        Route("/api/events", events_endpoint(hub, lambda r: _query(r, ()))),
    ]


def _check_request(request: Request, source: DataSource, settings: Mapping[str, Any]) -> None:
    """Refuse an action that is off (read-only), cross-site, not JSON, or not an operator's."""
    if not source.capabilities.actions:
        raise HTTPException(403, source.capabilities.no_actions)
    if settings["read_only"]:
        raise HTTPException(403, "the dashboard is read-only: alarm actions are off")
    origin = request.headers.get("origin")
    if origin is not None and origin != f"{request.url.scheme}://{request.headers.get('host')}":
        raise HTTPException(
            403, f"a request from another site ({origin[:100]}) may not change alarms"
        )
    may_act(settings["access"], user_of(request))
    ctype = request.headers.get("content-type", "").split(";")[0].strip()
    if ctype != "application/json":
        raise HTTPException(415, f"an action's body must be application/json, got {ctype!r}")


def _duration(body: Mapping[str, Any], action: str, longest_s: float) -> float | None:
    """The shelve's duration, s, at most ``longest_s`` (the alarm's ``max_shelve_s``)."""
    allowed = {"for"} if action == "shelve" else set()
    extra = sorted(set(body) - allowed)
    if extra:
        expected = ", ".join(sorted(allowed)) or "no field"
        hint = "; the journal names the signed-in user" if extra[0] == "by" else ""
        raise ParameterError(f"unknown field {extra[0]!r}; expected: {expected}{hint}")
    if action != "shelve":
        return None
    given = body.get("for")
    if not isinstance(given, str) or len(given) > 40:
        raise ParameterError("shelve needs 'for': a duration such as 1h or 8h")
    duration = parse_duration(given)
    if duration > longest_s:
        raise ParameterError(
            parameter="for",
            expected=f"a duration of at most {span_text(longest_s)} (the alarm's max_shelve_s)",
            given=given,
        )
    return duration


def _action_endpoint(source: DataSource, settings: Mapping[str, Any]) -> Callable[[Request], Any]:
    async def action(request: Request) -> Response:
        _query(request, ())
        _check_request(request, source, settings)
        act = request.path_params["action"]
        if act not in ACTIONS:
            raise NotFound(f"unknown alarm action {act!r}; expected one of {', '.join(ACTIONS)}")
        body = json_object(await read_body(request, MAX_BODY, settings["body_timeout_s"]))
        name = await run_in_threadpool(_valve, source, request.path_params["name"])
        longest = await run_in_threadpool(source.max_shelve_s, name)
        duration = _duration(body, act, longest)
        user: User | None = user_of(request)
        by = "web" if user is None else user.name

        def run() -> dict[str, object]:
            with source.open() as store:
                return apply_action(
                    store, name, act, time.time(), duration_s=duration, by=by
                ).to_dict()

        return _json(await run_in_threadpool(run))

    return action


def _lifespan(source: DataSource, hub: EventHub) -> Callable[[Starlette], Any]:
    def warm() -> None:
        try:
            source.fleet(time.time())
        except (ValvewatchError, OSError) as exc:
            logger.warning("dashboard: could not read the store ahead: %s", exc)

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        # read every valve's last window while the server starts, so the first fleet
        # page after a restart does not wait for it
        warming = asyncio.get_running_loop().run_in_executor(None, warm)
        yield
        await hub.aclose()
        await warming
        source.close()

    return lifespan


def _access(token: str | None, users: Users | None) -> Access:
    """The dashboard's users: those of ``users`` (reading then needs one), and the single
    ``token`` as one operator named ``operator`` (alone, it guards the actions only)."""
    from .._users import Role, hash_secret

    listed = list(users or ())
    if token:
        listed.append(User("operator", Role.OPERATOR, hash_secret(token, log2_n=12)))
    return Access(Users(listed), read_needs_user=bool(users))


def create_app(
    store: str | Path,
    *,
    token: str | None = None,
    users: Users | None = None,
    read_only: bool = False,
    poll_s: float = 5.0,
    models: Mapping[str, Mapping[str, Any]] | None = None,
    allowed: frozenset[str] | None = None,
    body_timeout_s: float = BODY_TIMEOUT_S,
    watch_s: float = 0.5,
    heartbeat_s: float = 15.0,
    max_streams: int = 32,
    tags: Mapping[str, Mapping[str, Any]] | None = None,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    timezone: str | None = None,
) -> Starlette:
    """The dashboard over the store directory ``store``, or over fleet results.

    Parameters
    ----------
    store : str or path-like
        The monitor's store, or a fleet results directory (``fleet detect --out``;
        served read-only, without alarms). A :class:`DataError` if it is neither or
        cannot be read.
    token : str, optional
        One operator's token (``Authorization: Bearer TOKEN``), named ``operator`` in the
        journal. Alone, it guards the actions only; reading stays open.
    users : Users, optional
        Named viewers and operators (:func:`valvewatch._users.users_from_tables`); with
        them every page and endpoint needs a user (``Authorization: Basic`` name and
        password, or ``Bearer`` token), viewers read and operators act, and each action is
        journaled with the operator's name. Without users or token anyone reaching the
        dashboard may act, journaled as ``web``.
    read_only : bool
        Refuse every alarm action (403).
    poll_s : float
        How often the pages refresh their data, s.
    models : mapping of str to dict, optional
        Each valve's model facts, shown on its page (see :func:`models_from_config`).
    allowed : frozenset of str, optional
        The host names a request's ``Host`` may name (:func:`~._guard.allowed_hosts`;
        default: the loopback names).
    body_timeout_s : float
        The longest an action's body may take to arrive, s.
    watch_s, heartbeat_s, max_streams
        Live updates (``/api/events``): how often the data's version is looked at (s),
        the heartbeat without changes (s), and the most streams open at once.
    tags : mapping of str to dict, optional
        Each valve's tag metadata ``{description, service, area, unit}``, shown on its
        tile and page (:func:`~._tags.check_tags`; :func:`~._tags.read_tags` reads a
        monitor configuration's or a fleet manifest's).
    ranges : mapping of str to (float, float), optional
        Each valve's position at 0 % and 100 % of stroke (for the health figures).
    timezone : str, optional
        An IANA time zone (``Europe/Warsaw``) in which the pages show times beside UTC;
        without it, the browser's own zone.
    """
    if not (isinstance(poll_s, int | float) and math.isfinite(poll_s) and poll_s > 0):
        raise ParameterError(f"poll_s must be positive, got {poll_s!r}")
    tz = time_zone(timezone)
    source = open_source(store, models, check_tags(tags), ranges)
    access = _access(token, users)
    body = FleetJson(source)
    settings = {
        "store": Path(store).name or str(store),
        "token_required": bool(token) and not users,
        "read_only": bool(read_only) or not source.capabilities.actions,
        "poll_s": float(poll_s),
        "access": access,
        "body_timeout_s": float(body_timeout_s),
        "tz": tz,
        "tz_name": timezone,
        "fleet_json": body,
    }
    hub = EventHub(
        source.version, watch_s=watch_s, heartbeat_s=heartbeat_s, max_clients=max_streams
    )
    handlers: dict[Any, Any] = {Exception: _on_error, HTTPException: _on_error}
    handlers[ValvewatchError] = _on_error
    routes: list[Route | Mount] = [_page_route(p, source, settings) for p in PAGES]
    routes += _api_routes(source, hub, body)
    routes += [
        Route("/api/alarms/{name}/{action}", _action_endpoint(source, settings), methods=["POST"]),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    app = Starlette(
        routes=routes,
        exception_handlers=handlers,
        middleware=[
            Middleware(_SecurityHeaders),
            Middleware(HostGuard, allowed=allowed or allowed_hosts("127.0.0.1")),
            Middleware(AuthGate, access=access),
        ],
        lifespan=_lifespan(source, hub),
    )
    app.state.events = hub
    return app
