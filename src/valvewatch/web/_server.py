"""Running the dashboard under uvicorn, the binding rule (safe by default), the users file.

A dashboard bound beyond loopback must protect its actions (users, a token) or have none
(read-only), and every secret it is given in plain text must be one a guess does not
find (:func:`~valvewatch._users.check_secret_strength`). Its connections must send a
request's head within ``timeout_s`` (:func:`~._http.timed_protocol`), an action's body
must arrive within the same time, and it can speak HTTPS (``tls_cert``, ``tls_key``).
"""

from __future__ import annotations

import ipaddress
import logging
import sys
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .._errors import ParameterError, ValvewatchError
from .._users import Users, check_secret_strength, users_from_tables

__all__ = [
    "MAX_USERS_BYTES",
    "SERVE_WORDS",
    "TABLE_WORDS",
    "check_binding",
    "config_tags",
    "is_loopback",
    "models_from_config",
    "read_users",
    "serve",
]

logger = logging.getLogger(__name__)

#: The largest users file read, bytes.
MAX_USERS_BYTES = 1 << 20
#: How long a connection may take to send a request's head, and an action its body, s.
DEFAULT_TIMEOUT_S = 10.0

#: How :func:`check_binding` names what it refuses, for ``valvewatch serve``'s options ...
SERVE_WORDS = {
    "host": "--host",
    "users": "--users FILE.toml",
    "token": "token",
    "token_set": "--token TOKEN",
    "read_only": "--read-only",
}
#: ... and for a monitor configuration's ``[web]`` table.
TABLE_WORDS = {
    "host": "'host'",
    "users": "'users' (a users file)",
    "token": "'token'",
    "token_set": "'token'",
    "read_only": "read_only = true",
}


def is_loopback(host: str) -> bool:
    """Whether ``host`` is a loopback address (127.0.0.0/8, ::1) or ``localhost``."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_binding(
    host: str,
    port: int,
    token: str | None,
    read_only: bool,
    users: Users | None = None,
    plain_secrets: Iterable[tuple[str, str]] = (),
    words: Mapping[str, str] = SERVE_WORDS,
) -> None:
    """Refuse to bind beyond loopback with alarm actions unprotected or guessable secrets.

    Parameters
    ----------
    host, port : the address to bind.
    token : str or None
        The single operator token (``--token``).
    read_only : bool
        Whether every action is refused.
    users : Users, optional
        The users of a users file.
    plain_secrets : iterable of (name, secret)
        Secrets given in plain text (a users file's ``password`` entries), by the name
        an error should give them.
    words : mapping
        How an error names ``host``, ``users``, ``token`` and ``read_only``:
        :data:`SERVE_WORDS` (``serve``'s options) or :data:`TABLE_WORDS` (the keys of a
        monitor configuration's ``[web]`` table).

    Raises
    ------
    ParameterError
        If ``port`` is not 0..65535; if ``host`` is not loopback while actions are
        allowed and neither users nor a token are given; or, beyond loopback, if the
        token or a plain secret is shorter than 16 characters or easy to guess.
    """
    if not 0 <= port <= 65535:
        raise ParameterError(parameter="port", expected="an integer 0..65535", given=port)
    if is_loopback(host):
        return
    if not token and not users and not read_only:
        raise ParameterError(
            f"{words['host']} {host} is reachable from other machines: give {words['users']} "
            f"or {words['token_set']} (needed by acknowledge and shelve), or {words['read_only']}"
        )
    if token is not None:
        check_secret_strength(token, words["token"])
    for name, secret in plain_secrets:
        try:
            check_secret_strength(secret, name)
        except ParameterError as exc:  # a file's entry, not a parameter
            raise ParameterError(str(exc)) from None


def read_users(path: str | Path, *, option: str = "--users") -> tuple[Users, list[tuple[str, str]]]:
    """The users of a users file, and its secrets given in plain text.

    The file is TOML of ``[[user]]`` tables, each with ``name``, ``role`` (``operator``
    or ``viewer``) and either ``password_hash`` (from ``valvewatch user hash`` or
    ``valvewatch user token``) or ``password`` (the secret itself)::

        [[user]]
        name = "ana"
        role = "operator"
        password_hash = "scrypt$14$8$1$..."

    Raises
    ------
    ParameterError
        One line naming the file (and the table and key) of the first problem.
    """
    from ..model import read_file_text

    name = str(path)
    try:
        text = read_file_text(path, f"{option} {name}", kind="users file", limit=MAX_USERS_BYTES)
        doc = tomllib.loads(text)
    except ValvewatchError as exc:
        raise ParameterError(str(exc)) from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{option} {name}: not TOML ({exc})") from None
    except RecursionError:
        raise ParameterError(f"{option} {name}: nested too deeply") from None
    unknown = sorted(set(doc) - {"user"})
    if unknown:
        raise ParameterError(f"{option} {name}: unknown key {unknown[0]!r} (expected [[user]])")
    tables = doc.get("user")
    if not isinstance(tables, list) or not tables:
        raise ParameterError(f"{option} {name}: no [[user]] table (name, role, password_hash)")
    users = users_from_tables(tables, source=f"{option} {name}")
    plain = [
        (f"{option} {name} user[{i}].password", t["password"])
        for i, t in enumerate(tables)
        if isinstance(t.get("password"), str)
    ]
    return users, plain


def models_from_config(config: str | Path) -> dict[str, dict[str, Any]]:
    """Each valve's model facts from a monitor configuration (its models are loaded).

    Raises
    ------
    ConfigError
        If the configuration has a problem (all of them are named).
    """
    from ..live import load_config
    from ..model import model_facts

    cfg = load_config(config)
    return {v.name: model_facts(v.model, v.model_path) for v in cfg.valves}


def config_tags(
    config: str | Path | None, tags: Mapping[str, Mapping[str, Any]] | None
) -> tuple[dict[str, dict[str, Any]], dict[str, tuple[float, float]]]:
    """The tag metadata and position ranges of a monitor configuration, with ``tags``
    over them (a valve's entry in ``tags`` replaces the configuration's)."""
    from ._tags import check_tags, position_ranges, read_tags

    merged: dict[str, dict[str, Any]] = {}
    ranges: dict[str, tuple[float, float]] = {}
    if config is not None:
        merged = dict(read_tags(config))
        ranges = position_ranges(config)
    merged |= check_tags(tags)
    return merged, ranges


def check_tls(
    cert: str | Path | None,
    key: str | Path | None,
    names: tuple[str, str] = ("tls_cert", "tls_key"),
) -> None:
    """Refuse half a TLS set-up, or files that are missing or do not make one; ``names``
    are what the errors call the two."""
    if (cert is None) != (key is None):
        given, missing = names if key is None else names[::-1]
        raise ParameterError(f"{given} needs {missing} too", params=names)
    if cert is None or key is None:
        return
    import ssl

    for option, p in zip(names, (cert, key), strict=True):
        if not Path(p).is_file():
            raise ParameterError(f"{option} {p}: no such file", params=names)
    try:
        ssl.create_default_context(ssl.Purpose.CLIENT_AUTH).load_cert_chain(cert, key)
    except (ssl.SSLError, OSError, ValueError) as exc:
        raise ParameterError(
            f"{names[0]} {cert} and {names[1]} {key} do not make a certificate and its key "
            f"(PEM): {exc}",
            params=names,
        ) from None


def serve(
    store: str | Path,
    *,
    host: str = "127.0.0.1",
    port: int = 8050,
    token: str | None = None,
    users: Users | None = None,
    read_only: bool = False,
    poll_s: float = 5.0,
    config: str | Path | None = None,
    allowed_host: Iterable[str] = (),
    tls_cert: str | Path | None = None,
    tls_key: str | Path | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    models: Mapping[str, Mapping[str, Any]] | None = None,
    tags: Mapping[str, Mapping[str, Any]] | None = None,
    timezone: str | None = None,
) -> None:
    """Serve the dashboard over ``store`` until interrupted (needs ``valvewatch[web]``).

    ``store`` is a monitor's store or a fleet results directory. SIGINT or SIGTERM
    ends the open live-update streams and stops the server. ``config``, a monitor
    configuration, gives each valve's model, tag metadata and position range for its
    page; ``tags`` (``valve -> {description, service, area, unit}``) adds to or replaces
    its tag metadata. ``timezone`` (IANA) is the zone the pages show beside UTC (default:
    the browser's). ``allowed_host`` adds host names to the loopback names and
    ``host``; ``tls_cert`` and ``tls_key`` (PEM) make it speak HTTPS; ``timeout_s``
    bounds a request's head and an action's body. Once it listens, one line on stderr
    names its address (the port chosen for ``port`` 0).
    """
    from ._app import create_app
    from ._events import closing_server
    from ._guard import allowed_hosts

    check_binding(host, port, token, read_only, users)
    check_tls(tls_cert, tls_key)
    if not timeout_s > 0:
        raise ParameterError(parameter="timeout_s", expected="a positive number", given=timeout_s)
    allowed = allowed_hosts(host, allowed_host)
    if models is None and config is not None:
        models = models_from_config(config)
    tags, ranges = config_tags(config, tags)
    app = create_app(
        store,
        token=token,
        users=users,
        read_only=read_only,
        poll_s=poll_s,
        models=models,
        allowed=allowed,
        body_timeout_s=timeout_s,
        tags=tags,
        ranges=ranges,
        timezone=timezone,
    )
    server_config = uvicorn_config(app, host, port, timeout_s, tls_cert, tls_key)
    scheme = "https" if tls_cert else "http"
    server = closing_server(server_config, app.state.events, on_start=_announce(scheme, store))
    server.run()


def uvicorn_config(
    app: Any,
    host: str,
    port: int,
    timeout_s: float,
    tls_cert: str | Path | None,
    tls_key: str | Path | None,
) -> Any:
    """The uvicorn configuration of a dashboard, the same for ``serve`` and the monitor's."""
    import uvicorn

    from ._http import timed_protocol

    return uvicorn.Config(
        app,
        host=host,
        port=port,
        http=timed_protocol(timeout_s),
        log_level="warning",
        server_header=False,
        timeout_graceful_shutdown=5,
        timeout_keep_alive=5,
        ssl_certfile=None if tls_cert is None else str(tls_cert),
        ssl_keyfile=None if tls_key is None else str(tls_key),
    )


def _announce(scheme: str, store: str | Path) -> Any:
    def said(server: Any) -> None:
        for s in server.servers:
            for sock in s.sockets:
                h, p = sock.getsockname()[:2]
                shown = f"[{h}]" if ":" in h else h
                print(
                    f"valvewatch serve: the dashboard of {store} on {scheme}://{shown}:{p}/",
                    file=sys.stderr,
                    flush=True,
                )

    return said
