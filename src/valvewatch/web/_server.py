"""Running the dashboard under uvicorn, and the binding rule (safe by default)."""

from __future__ import annotations

import ipaddress
import logging
from pathlib import Path

from .._errors import ParameterError

__all__ = ["check_binding", "is_loopback", "serve"]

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


def serve(
    store: str | Path,
    *,
    host: str = "127.0.0.1",
    port: int = 8050,
    token: str | None = None,
    read_only: bool = False,
    poll_s: float = 5.0,
) -> None:
    """Serve the dashboard over ``store`` until interrupted (needs ``valvewatch[web]``)."""
    import uvicorn

    from ._app import create_app

    check_binding(host, port, token, read_only)
    app = create_app(store, token=token, read_only=read_only, poll_s=poll_s)
    logger.info(
        "dashboard of %s on http://%s:%d/%s", store, host, port, " (read-only)" if read_only else ""
    )
    uvicorn.run(app, host=host, port=port, log_level="warning", server_header=False)
