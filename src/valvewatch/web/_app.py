"""The dashboard's ASGI application (Starlette): pages, JSON endpoints, alarm actions.

Routes::

    GET  /                               the fleet page
    GET  /valves/{name}                  one valve's page
    GET  /alarms                         the alarm list
    GET  /api/valves                     every valve: NE 107 status, alarm, last window
    GET  /api/valves/{name}              one valve: state and alarm history
    GET  /api/valves/{name}/windows      ?since=T&until=T&points=N: min/max-decimated trend
    GET  /api/valves/{name}/trace        ?since=T&until=T&points=N: measured and predicted
                                         position, input and residual, min/max-decimated
    GET  /api/alarms                     ?all=1 also lists alarms in the normal state
    GET  /api/events                     server-sent events: "change" when the data change
    POST /api/alarms/{name}/{action}     ack, shelve ({"for": "8h"}), unshelve, suppress,
                                         unsuppress; JSON body, optional "by"
    GET  /static/...                     the pages' scripts, styles and chart code

Every bad parameter is a 4xx with a one-line message (JSON under ``/api/``, a page
elsewhere); nothing a request says reaches a page unescaped.

The data come from a monitor's store (:class:`StoreReader`) or from a fleet results
directory (:class:`FleetResultsReader`, read-only, no alarms): both answer the same
calls, so the routes do not ask which.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import json
import logging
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
from ..live import ACTIONS, apply_action, check_valve_name, parse_duration, parse_time
from ..report import dumps
from ._data import MAX_POINTS
from ._events import events_endpoint
from ._fleet_json import FleetJson
from ._fleet_pages import results_alarms_page, results_valve_page
from ._fleet_source import NO_ALARMS, READ_ONLY, DataSource, open_source
from ._pages import alarms_page as store_alarms_page
from ._pages import error_page, fleet_page
from ._pages import valve_page as store_valve_page
from ._watch import EventHub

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
_REASONS |= {405: "Method not allowed", 409: "Conflict", 413: "Request too large"}
_REASONS |= {415: "Unsupported media type", 500: "Internal error", 503: "Store unavailable"}
#: The longest JSON body an action accepts, bytes.
MAX_BODY = 4096


class NotFound(ValvewatchError):
    """A valve, page or file that does not exist (404)."""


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


Reader = DataSource  # a store or fleet results


def _valve(reader: Reader, name: str) -> str:
    check_valve_name(name)
    if not reader.has_valve(name):
        raise NotFound(f"{_WHAT[reader.kind]} no valve {name!r}")
    return name


_WHAT = {"store": "the store has", "fleet": "the fleet results have"}
_PAGES = {
    "store": (store_valve_page, store_alarms_page),
    "fleet": (results_valve_page, results_alarms_page),
}


def _int(text: str, name: str, lo: int, hi: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise ParameterError(f"{name} must be an integer {lo}..{hi}, got {text!r}") from None
    if not lo <= v <= hi:
        raise ParameterError(f"{name} must be an integer {lo}..{hi}, got {v}")
    return v


def _routes(reader: Reader, settings: Mapping[str, Any], hub: EventHub) -> list[Route | Mount]:
    # the same routes over either source; fleet results have pages of their own
    valve_page, alarms_page = _PAGES[reader.kind]
    body = FleetJson(reader)  # /api/valves, serialized once per change

    def fleet(request: Request) -> Response:
        _query(request, ())
        return HTMLResponse(fleet_page(settings))

    def alarms(request: Request) -> Response:
        _query(request, ())
        return HTMLResponse(alarms_page(settings))

    def valve(request: Request) -> Response:
        _query(request, ())
        name = _valve(reader, request.path_params["name"])
        with reader.open() as store:
            return HTMLResponse(valve_page(settings, reader.valve(store, name)))

    def api_valves(request: Request) -> Response:
        _query(request, ())
        return Response(body.body(time.time()), media_type="application/json")

    def api_valve(request: Request) -> Response:
        _query(request, ())
        name = _valve(reader, request.path_params["name"])
        with reader.open() as store:
            return _json(reader.valve(store, name))

    def _span(request: Request) -> tuple[str, float | None, float | None, int]:
        """A valve span request's checked ``name, since, until, points``."""
        q = _query(request, ("since", "until", "points"))
        name = _valve(reader, request.path_params["name"])
        now = time.time()
        since = parse_time(q["since"], now) if "since" in q else None
        until = parse_time(q["until"], now) if "until" in q else None
        return name, since, until, _int(q.get("points", "1000"), "points", 1, MAX_POINTS)

    def api_windows(request: Request) -> Response:
        return _json(reader.windows(*_span(request)))

    def api_trace(request: Request) -> Response:
        return _json(reader.trace(*_span(request)))

    def api_alarms(request: Request) -> Response:
        q = _query(request, ("all",))
        if q.get("all", "0") not in ("0", "1"):
            raise ParameterError(f"all must be 0 or 1, got {q['all']!r}")
        rows = reader.alarms(include_normal=q.get("all") == "1")
        return _json({"alarms": rows, **({"note": NO_ALARMS} if reader.kind == "fleet" else {})})

    return [
        Route("/", fleet),
        Route("/alarms", alarms),
        Route("/valves/{name}", valve),
        Route("/api/valves", api_valves),
        Route("/api/valves/{name}", api_valve),
        Route("/api/valves/{name}/windows", api_windows),
        Route("/api/valves/{name}/trace", api_trace),
        Route("/api/alarms", api_alarms),
        Route("/api/events", events_endpoint(hub, lambda r: _query(r, ()))),
        Route("/api/alarms/{name}/{action}", _action_endpoint(reader, settings), methods=["POST"]),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]


def _check_request(request: Request, settings: Mapping[str, Any]) -> None:
    """Refuse an action that is off (read-only), cross-site, not JSON, or lacks the token."""
    if settings.get("source") == "fleet":
        raise HTTPException(403, READ_ONLY)
    if settings["read_only"]:
        raise HTTPException(403, "the dashboard is read-only: alarm actions are off")
    origin = request.headers.get("origin")
    if origin is not None and origin != f"{request.url.scheme}://{request.headers.get('host')}":
        raise HTTPException(403, f"a request from another site ({origin}) may not change alarms")
    ctype = request.headers.get("content-type", "").split(";")[0].strip()
    if ctype != "application/json":
        raise HTTPException(415, f"an action's body must be application/json, got {ctype!r}")
    token = settings["token"]
    if token:
        auth = request.headers.get("authorization", "")
        given = auth[7:] if auth.startswith("Bearer ") else ""
        if not hmac.compare_digest(given.encode(), token.encode()):
            raise HTTPException(401, "a valid token is needed (Authorization: Bearer TOKEN)")


def _parse_body(raw: bytes, action: str) -> tuple[float | None, str]:
    if len(raw) > MAX_BODY:
        raise HTTPException(413, f"an action's body may have at most {MAX_BODY} bytes")
    try:
        body = json.loads(raw or b"{}")
    except (ValueError, UnicodeDecodeError):
        raise ParameterError("the body is not valid JSON") from None
    if not isinstance(body, dict):
        raise ParameterError("the body must be a JSON object")
    allowed = {"by", "for"} if action == "shelve" else {"by"}
    extra = sorted(set(body) - allowed)
    if extra:
        raise ParameterError(f"unknown field {extra[0]!r}; expected: {', '.join(sorted(allowed))}")
    by = body.get("by", "web")
    if not isinstance(by, str) or len(by) > 64:
        raise ParameterError("'by' must be a text of at most 64 characters")
    duration = None
    if action == "shelve":
        if not isinstance(body.get("for"), str):
            raise ParameterError("shelve needs 'for': a duration such as 1h or 8h")
        duration = parse_duration(body["for"])
    return duration, by


def _action_endpoint(reader: Reader, settings: Mapping[str, Any]) -> Callable[[Request], Any]:
    async def action(request: Request) -> Response:
        _query(request, ())
        _check_request(request, settings)
        act = request.path_params["action"]
        if act not in ACTIONS:
            raise NotFound(f"unknown alarm action {act!r}; expected one of {', '.join(ACTIONS)}")
        duration, by = _parse_body(await request.body(), act)
        name = await run_in_threadpool(_valve, reader, request.path_params["name"])

        def run() -> dict[str, object]:
            with reader.open() as store:
                return apply_action(
                    store, name, act, time.time(), duration_s=duration, by=by
                ).to_dict()

        return _json(await run_in_threadpool(run))

    return action


def create_app(
    store: str | Path,
    *,
    token: str | None = None,
    read_only: bool = False,
    poll_s: float = 5.0,
    models: Mapping[str, Mapping[str, Any]] | None = None,
    watch_s: float = 0.5,
    heartbeat_s: float = 15.0,
    max_streams: int = 32,
) -> Starlette:
    """The dashboard over the store directory ``store``, or over fleet results.

    Parameters
    ----------
    store : str or path-like
        The monitor's store, or a fleet results directory (``fleet detect --out``;
        served read-only, without alarms). A :class:`DataError` if it is neither or
        cannot be read.
    token : str, optional
        When set, alarm actions need ``Authorization: Bearer TOKEN``.
    read_only : bool
        Refuse every alarm action (403).
    poll_s : float
        How often the pages refresh their data, s.
    models : mapping of str to dict, optional
        Each valve's model facts, shown on its page (see :func:`models_from_config`).
    watch_s, heartbeat_s, max_streams
        Live updates (``/api/events``): how often the data's version is looked at (s),
        the heartbeat without changes (s), and the most streams open at once.
    """
    if not poll_s > 0:
        raise ParameterError(f"poll_s must be positive, got {poll_s!r}")
    reader = open_source(store, models)
    fleet = reader.kind == "fleet"
    settings = {
        "store": Path(store).name or str(store),
        "token": token or None,
        "read_only": bool(read_only) or fleet,
        "poll_s": float(poll_s),
        "source": reader.kind,
    }
    hub = EventHub(
        reader.version, watch_s=watch_s, heartbeat_s=heartbeat_s, max_clients=max_streams
    )

    def warm() -> None:
        try:
            reader.fleet(time.time())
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
        reader.close()

    handlers: dict[Any, Any] = {Exception: _on_error, HTTPException: _on_error}
    handlers[ValvewatchError] = _on_error
    app = Starlette(
        routes=_routes(reader, settings, hub),
        exception_handlers=handlers,
        middleware=[Middleware(_SecurityHeaders)],
        lifespan=lifespan,
    )
    app.state.events = hub
    return app
