"""The dashboard started by ``valvewatch monitor`` when its configuration has a ``[web]`` table.

::

    [web]
    host = "127.0.0.1"        # default; any other address needs token (or read_only)
    port = 8050
    token = "..."             # one operator's token (Authorization: Bearer ...); beyond
                          # loopback at least 16 varied characters
    read_only = false
    poll_s = 5.0              # how often the pages refresh

The table is read and checked (every problem named with its key) before the monitor
starts; the dashboard then runs in the monitor's event loop and stops with it.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import tomllib
from collections.abc import Awaitable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._errors import ParameterError
from .._users import Users
from ..live import ConfigError, Store
from ._server import DEFAULT_TIMEOUT_S, check_binding, check_tls

__all__ = ["WebSettings", "run_dashboard", "web_settings"]

logger = logging.getLogger(__name__)

_KEYS = {"host", "port", "token", "read_only", "poll_s"}


@dataclass(frozen=True)
class WebSettings:
    """The ``[web]`` table of a monitor configuration (see the module's description)."""

    host: str = "127.0.0.1"
    port: int = 8050
    token: str | None = None
    read_only: bool = False
    poll_s: float = 5.0


def _check(t: dict[str, Any], problems: list[str]) -> WebSettings:
    d = WebSettings()
    for k in sorted(set(t) - _KEYS):
        problems.append(f"unknown key {k!r} (expected one of {', '.join(sorted(_KEYS))})")
    host, port, token = t.get("host", d.host), t.get("port", d.port), t.get("token", d.token)
    ro, poll = t.get("read_only", d.read_only), t.get("poll_s", d.poll_s)
    if not isinstance(host, str) or not host:
        problems.append(f"'host' must be an address such as 127.0.0.1, got {host!r}")
    if not isinstance(port, int) or isinstance(port, bool):
        problems.append(f"'port' must be an integer 0..65535, got {port!r}")
    if token is not None and not isinstance(token, str):
        problems.append(f"'token' must be a text, got {token!r}")
    if not isinstance(ro, bool):
        problems.append(f"'read_only' must be true or false, got {ro!r}")
    ok_poll = isinstance(poll, int | float) and not isinstance(poll, bool)
    if not (ok_poll and math.isfinite(poll) and poll > 0):
        problems.append(f"'poll_s' must be a positive number of seconds, got {poll!r}")
    return WebSettings(host, port, token, ro, float(poll) if ok_poll else d.poll_s)


def web_settings(config: str | Path) -> WebSettings | None:
    """The ``[web]`` table of the monitor configuration ``config``, or None without one.

    Raises
    ------
    ConfigError
        Naming the file, ``[web]`` and every key with a problem, in one line.
    """
    try:
        doc = tomllib.loads(Path(config).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{config}: cannot read the configuration ({exc})") from None
    t = doc.get("web")
    if t is None:
        return None
    if not isinstance(t, dict):
        raise ConfigError(f"{config}: [web]: must be a table")
    problems: list[str] = []
    s = _check(t, problems)
    if not problems:
        try:
            check_binding(s.host, s.port, s.token, s.read_only)
        except ParameterError as exc:
            text = str(exc).replace("--host", "'host'").replace("--token", "'token'")
            text = text.replace("--users FILE.toml or ", "")
            problems.append("'token'" + text[5:] if text.startswith("token ") else text)
    if problems:
        raise ConfigError(f"{config}: [web]: " + "; ".join(problems))
    return s


async def run_dashboard(
    store: str | Path,
    settings: WebSettings,
    until: Awaitable[Any],
    *,
    users: Users | None = None,
    allowed_host: Iterable[str] = (),
    tls_cert: str | Path | None = None,
    tls_key: str | Path | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    tags: Mapping[str, Mapping[str, Any]] | None = None,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    timezone: str | None = None,
) -> None:
    """Serve the dashboard over ``store`` in this event loop until ``until`` is done.

    ``users``, ``allowed_host``, ``tls_cert``, ``tls_key`` and ``timeout_s`` are
    :func:`~._server.serve`'s; ``tags`` (``valve -> {description, service, area,
    unit}``, as the monitor configuration gives them), ``ranges`` (each valve's
    ``position_range``) and ``timezone`` (IANA) are :func:`~._app.create_app`'s. A
    dashboard that cannot start (its port taken) is logged and the monitor goes on.
    """
    import uvicorn

    from ._app import create_app
    from ._guard import allowed_hosts
    from ._http import timed_protocol

    check_tls(tls_cert, tls_key)
    Store(store, create=True).close()  # the monitor creates it the same way
    app = create_app(
        store,
        token=settings.token,
        users=users,
        read_only=settings.read_only,
        poll_s=settings.poll_s,
        allowed=allowed_hosts(settings.host, allowed_host),
        body_timeout_s=timeout_s,
        tags=tags,
        ranges=ranges,
        timezone=timezone,
    )
    config = uvicorn.Config(
        app,
        host=settings.host,
        port=settings.port,
        http=timed_protocol(timeout_s),
        log_level="warning",
        ssl_certfile=None if tls_cert is None else str(tls_cert),
        ssl_keyfile=None if tls_key is None else str(tls_key),
    )
    server = _quiet_server(config)
    task = asyncio.ensure_future(_serve(server))
    watched = asyncio.ensure_future(until)
    await asyncio.wait([task, watched], return_when=asyncio.FIRST_COMPLETED)
    app.state.events.close()  # open live-update streams would hold up the stop
    server.should_exit = True
    await task
    if not server.started:
        logger.error(
            "monitor: the dashboard could not start on %s:%d", settings.host, settings.port
        )
    else:
        logger.info("monitor: dashboard on http://%s:%d/ stopped", settings.host, settings.port)


async def _serve(server: Any) -> None:
    # uvicorn ends with SystemExit when it cannot bind; caught here, inside the task, so
    # that it does not stop the monitor's event loop
    with contextlib.suppress(SystemExit):
        await server.serve()


def _quiet_server(config: Any) -> Any:
    """uvicorn's server, leaving SIGINT and SIGTERM to the monitor."""
    import uvicorn

    class Quiet(uvicorn.Server):
        @contextlib.contextmanager
        def capture_signals(self) -> Iterator[None]:
            yield

    return Quiet(config)
