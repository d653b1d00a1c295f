"""Running the dashboard under uvicorn, and the binding rule (safe by default)."""

from __future__ import annotations

import ipaddress
import logging
from pathlib import Path
from typing import Any

from .._errors import ParameterError

__all__ = ["check_binding", "is_loopback", "models_from_config", "serve"]

logger = logging.getLogger(__name__)


def is_loopback(host: str) -> bool:
    """Whether ``host`` is a loopback address (127.0.0.0/8, ::1) or ``localhost``."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_binding(host: str, port: int, token: str | None, read_only: bool) -> None:
    """Refuse to bind beyond loopback with alarm actions on and no token.

    Raises
    ------
    ParameterError
        If ``port`` is not 0..65535, or ``host`` is not loopback while actions are
        allowed (not ``read_only``) and no ``token`` is set.
    """
    if not 0 <= port <= 65535:
        raise ParameterError(f"--port must be 0..65535, got {port}")
    if not is_loopback(host) and not token and not read_only:
        raise ParameterError(
            f"--host {host} is reachable from other machines: give --token TOKEN (needed "
            "by acknowledge and shelve) or --read-only"
        )
    if token is not None and len(token) < 8:
        raise ParameterError("--token must have at least 8 characters")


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


def serve(
    store: str | Path,
    *,
    host: str = "127.0.0.1",
    port: int = 8050,
    token: str | None = None,
    read_only: bool = False,
    poll_s: float = 5.0,
    config: str | Path | None = None,
) -> None:
    """Serve the dashboard over ``store`` until interrupted (needs ``valvewatch[web]``).

    ``store`` is a monitor's store or a fleet results directory. SIGINT or SIGTERM
    ends the open live-update streams and stops the server.

    ``config``, a monitor configuration, gives each valve's model for its page.
    """
    import uvicorn

    from ._app import create_app
    from ._events import closing_server

    check_binding(host, port, token, read_only)
    models = None if config is None else models_from_config(config)
    app = create_app(store, token=token, read_only=read_only, poll_s=poll_s, models=models)
    logger.info(
        "dashboard of %s on http://%s:%d/%s", store, host, port, " (read-only)" if read_only else ""
    )
    server_config = uvicorn.Config(
        app,
        host=host,
        port=port,
        log_level="warning",
        server_header=False,
        timeout_graceful_shutdown=5,
    )
    closing_server(server_config, app.state.events).run()
