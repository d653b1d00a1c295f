"""The dashboard started by ``valvewatch monitor`` when its configuration has a ``[web]`` table.

::

    [web]
    host = "127.0.0.1"        # default; any other address needs users or token (or read_only)
    port = 8050
    users = "users.toml"      # named viewers and operators: the file serve --users takes
    token = "..."             # one operator's token (Authorization: Bearer ...); beyond
                              # loopback at least 16 varied characters
    read_only = false
    poll_s = 5.0              # the most often a page redraws
    allowed_host = ["hmi.plant.example"]   # host names it is reached by (serve --allowed-host)
    tls_cert = "hmi.pem"      # with tls_key (PEM): HTTPS
    tls_key = "hmi.key"
    timeout_s = 10.0          # a request's head and an action's body must arrive within it
    timezone = "Europe/Warsaw"             # shown beside UTC (default: the browser's)

The keys are ``valvewatch serve``'s options and are checked by the same rules (file names
relative to the configuration's folder). The table is read and checked (every problem
named with its key) before the monitor starts; the dashboard then runs in the monitor's
event loop and stops with it, showing each valve's model, tag metadata and position range
from the configuration's ``[[valve]]`` tables.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import os
from collections.abc import Awaitable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._errors import ParameterError
from .._users import Users
from ..live import ConfigError, MonitorConfig, Store, load_config
from ._server import (
    DEFAULT_TIMEOUT_S,
    TABLE_WORDS,
    check_binding,
    check_tls,
    read_users,
    uvicorn_config,
)

__all__ = ["WebSettings", "run_dashboard", "web_settings"]

logger = logging.getLogger(__name__)

_KEYS = {
    "host",
    "port",
    "token",
    "read_only",
    "poll_s",
    "users",
    "allowed_host",
    "tls_cert",
    "tls_key",
    "timeout_s",
    "timezone",
}


@dataclass(frozen=True)
class WebSettings:
    """The ``[web]`` table of a monitor configuration (see the module's description).

    ``users_file``, ``tls_cert`` and ``tls_key`` are resolved against the configuration's
    folder; ``users`` holds the users file's users, read when the table was checked.
    """

    host: str = "127.0.0.1"
    port: int = 8050
    token: str | None = None
    read_only: bool = False
    poll_s: float = 5.0
    users_file: Path | None = None
    allowed_host: tuple[str, ...] = ()
    tls_cert: Path | None = None
    tls_key: Path | None = None
    timeout_s: float = DEFAULT_TIMEOUT_S
    timezone: str | None = None
    users: Users | None = field(default=None, compare=False, repr=False)

    @property
    def url(self) -> str:
        """Where the dashboard is reached on its bound address."""
        shown = f"[{self.host}]" if ":" in self.host else self.host
        return f"{'https' if self.tls_cert else 'http'}://{shown}:{self.port}/"


def _seconds(t: dict[str, Any], key: str, default: float, problems: list[str]) -> float:
    v = t.get(key, default)
    if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0:
        return float(v)
    problems.append(f"'{key}' must be a positive number of seconds, got {v!r}")
    return default


def _file(t: dict[str, Any], key: str, base: Path, problems: list[str]) -> Path | None:
    v = t.get(key)
    if v is None:
        return None
    if not isinstance(v, str) or not v.strip() or "\0" in v:
        problems.append(f"'{key}' must be a file name, got {v!r}")
        return None
    path = Path(os.path.expanduser(v))
    return path if path.is_absolute() else base / path


def _hosts(t: dict[str, Any], problems: list[str]) -> tuple[str, ...]:
    from ._guard import check_host_name

    v = t.get("allowed_host", [])
    items = [v] if isinstance(v, str) else v
    if not isinstance(items, list) or not all(isinstance(h, str) for h in items):
        problems.append(f"'allowed_host' must be a host name or an array of them, got {v!r}")
        return ()
    try:
        return tuple(check_host_name(h) for h in items)
    except ParameterError as exc:
        problems.append(f"'allowed_host' must be {exc.expected}, got {exc.given!r}")
        return ()


def _is_zone(name: Any) -> bool:
    from ._words import time_zone

    try:
        return isinstance(name, str) and time_zone(name) is not None
    except ParameterError:
        return False


def _check(t: dict[str, Any], base: Path, problems: list[str]) -> WebSettings:
    """The table's keys one by one (their types and ranges), as settings."""
    d = WebSettings()
    for k in sorted(set(t) - _KEYS):
        problems.append(f"unknown key {k!r} (expected one of {', '.join(sorted(_KEYS))})")
    host, port, token = t.get("host", d.host), t.get("port", d.port), t.get("token", d.token)
    ro, tz = t.get("read_only", d.read_only), t.get("timezone")
    if not isinstance(host, str) or not host:
        problems.append(f"'host' must be an address such as 127.0.0.1, got {host!r}")
    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        problems.append(f"'port' must be an integer 0..65535, got {port!r}")
    if token is not None and not isinstance(token, str):
        problems.append(f"'token' must be a text, got {token!r}")
    if not isinstance(ro, bool):
        problems.append(f"'read_only' must be true or false, got {ro!r}")
    if tz is not None and not _is_zone(tz):
        problems.append(f"'timezone' must be an IANA time zone such as Europe/Warsaw, got {tz!r}")
    return WebSettings(
        host=host,
        port=port,
        token=token,
        read_only=ro,
        poll_s=_seconds(t, "poll_s", d.poll_s, problems),
        users_file=_file(t, "users", base, problems),
        allowed_host=_hosts(t, problems),
        tls_cert=_file(t, "tls_cert", base, problems),
        tls_key=_file(t, "tls_key", base, problems),
        timeout_s=_seconds(t, "timeout_s", d.timeout_s, problems),
        timezone=tz,
    )


def _guard(s: WebSettings) -> WebSettings:
    """``serve``'s refusals on checked settings: the users file read and its secrets
    judged, the binding, the host names, the certificate with its key."""
    from dataclasses import replace

    from ._guard import allowed_hosts

    users, plain = (
        (None, []) if s.users_file is None else read_users(s.users_file, option="'users'")
    )
    check_binding(s.host, s.port, s.token, s.read_only, users, plain, words=TABLE_WORDS)
    allowed_hosts(s.host, s.allowed_host)
    check_tls(s.tls_cert, s.tls_key, ("'tls_cert'", "'tls_key'"))
    return replace(s, users=users)


def web_settings(config: MonitorConfig | str | Path) -> WebSettings | None:
    """The ``[web]`` table of the monitor configuration ``config``, or None without one.

    ``config`` is a loaded configuration or its file (then loaded, models and all).

    Raises
    ------
    ConfigError
        Naming the file, ``[web]`` and every key with a problem, in one line.
    """
    cfg = config if isinstance(config, MonitorConfig) else load_config(config)
    if cfg.web is None:
        return None
    problems: list[str] = []
    s = _check(cfg.web, cfg.path.parent, problems)
    if not problems:
        try:
            s = _guard(s)
        except ParameterError as exc:
            problems.append(str(exc))
    if problems:
        raise ConfigError(f"{cfg.path}: [web]: " + "; ".join(problems))
    return s


def _views(cfg: MonitorConfig) -> dict[str, Any]:
    """What the valve pages show from the configuration: models, tags, position ranges."""
    from ..model import model_facts
    from ._tags import check_tags

    return {
        "models": {v.name: model_facts(v.model, v.model_path) for v in cfg.valves if v.model},
        "tags": check_tags({v.name: v.tags for v in cfg.valves}, str(cfg.path)),
        "ranges": {v.name: v.position_range for v in cfg.valves},
    }


async def run_dashboard(cfg: MonitorConfig, settings: WebSettings, until: Awaitable[Any]) -> None:
    """Serve the dashboard over ``cfg``'s store in this event loop until ``until`` is done.

    ``settings`` (:func:`web_settings`) are :func:`~._server.serve`'s options; each valve's
    page shows its model, tag metadata and position range from ``cfg``. A dashboard that
    cannot start (its port taken) is logged and the monitor goes on.
    """
    from ._app import create_app
    from ._guard import allowed_hosts

    Store(cfg.store_path, create=True).close()  # the monitor creates it the same way
    app = create_app(
        cfg.store_path,
        token=settings.token,
        users=settings.users,
        read_only=settings.read_only,
        poll_s=settings.poll_s,
        allowed=allowed_hosts(settings.host, settings.allowed_host),
        body_timeout_s=settings.timeout_s,
        timezone=settings.timezone,
        **_views(cfg),
    )
    s = settings
    config = uvicorn_config(app, s.host, s.port, s.timeout_s, s.tls_cert, s.tls_key)
    server = _quiet_server(config)
    task = asyncio.ensure_future(_serve(server))
    watched = asyncio.ensure_future(until)
    await asyncio.wait([task, watched], return_when=asyncio.FIRST_COMPLETED)
    app.state.events.close()  # open live-update streams would hold up the stop
    server.should_exit = True
    await task
    if not server.started:
        logger.error("monitor: the dashboard could not start on %s:%d", s.host, s.port)
    else:
        logger.info("monitor: dashboard on %s stopped", s.url)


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
