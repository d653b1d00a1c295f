"""The monitor's alarm webhook: a JSON notification POSTed on each raise and diagnosis.

:class:`Webhook` keeps the notifications in a bounded queue and sends them one at a time
from a task of the monitor's event loop, over asyncio streams (no thread): each attempt
has the configured timeout, a failed one is retried ``retries`` times, 1 s, 2 s, 4 s ...
apart (at most 30 s); a notification that is not delivered after them, or dropped
because the queue is full (:data:`MAX_PENDING`), is journaled for its valve
(``webhook_failed``), and monitoring goes on. A response with a status 200..299 is a
delivery. The notification's fields are in docs/monitoring.md ("Alarm notifications").
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import json
import logging
import ssl
import time
import urllib.parse
from collections.abc import Callable
from typing import Any

from ..config import WebhookConfig

__all__ = ["MAX_PENDING", "Webhook", "post_json"]

logger = logging.getLogger(__name__)

#: Notifications waiting to be sent, at most; beyond it the oldest is dropped (journaled).
MAX_PENDING = 100


async def post_json(url: str, body: bytes, timeout_s: float) -> int:
    """POST ``body`` (JSON) to ``url``; return the response's status code.

    Raises OSError, ValueError or asyncio.TimeoutError when it cannot be done within
    ``timeout_s`` (the whole exchange).
    """
    u = urllib.parse.urlsplit(url)
    port = u.port or (443 if u.scheme == "https" else 80)
    path = (u.path or "/") + (f"?{u.query}" if u.query else "")
    tls = ssl.create_default_context() if u.scheme == "https" else None

    async def exchange() -> int:
        reader, writer = await asyncio.open_connection(u.hostname, port, ssl=tls)
        try:
            head = (
                f"POST {path} HTTP/1.1\r\nHost: {u.netloc}\r\n"
                "Content-Type: application/json\r\nUser-Agent: valvewatch-monitor\r\n"
                f"Content-Length: {len(body)}\r\nConnection: close\r\n\r\n"
            )
            writer.write(head.encode("ascii") + body)
            await writer.drain()
            line = await reader.readline()
            parts = line.decode("latin-1").split()
            if len(parts) < 2 or not parts[1].isdigit():
                raise ValueError(f"not an HTTP response: {line[:60]!r}")
            return int(parts[1])
        finally:
            writer.close()
            with contextlib.suppress(Exception):
                await writer.wait_closed()

    return await asyncio.wait_for(exchange(), timeout=timeout_s)


class Webhook:
    """Send alarm notifications to ``config.url`` (see the module notes).

    Parameters
    ----------
    config : WebhookConfig
    journal : callable
        Called with ``(valve, wall_time, event, cause)`` for a notification not
        delivered.
    """

    def __init__(
        self, config: WebhookConfig, journal: Callable[[str, float, str, str], None]
    ) -> None:
        self.cfg = config
        self.journal = journal
        self._queue: collections.deque[dict[str, Any]] = collections.deque()
        self._wake = asyncio.Event()
        self.delivered = 0
        self.failed = 0

    def send(self, notification: dict[str, Any]) -> None:
        """Queue one notification (never blocks)."""
        if len(self._queue) >= MAX_PENDING:
            old = self._queue.popleft()
            self._failed(old, f"dropped: more than {MAX_PENDING} notifications waiting")
        self._queue.append(notification)
        self._wake.set()

    @property
    def pending(self) -> int:
        """Notifications not yet sent."""
        return len(self._queue)

    def _failed(self, n: dict[str, Any], why: str) -> None:
        self.failed += 1
        what = f"alarm notification ({n.get('event')}) to {self.cfg.url} not delivered: {why}"
        logger.warning("monitor: %s: %s", n.get("valve"), what)
        self.journal(str(n.get("valve")), time.time(), "webhook_failed", what)

    async def _deliver(self, n: dict[str, Any]) -> None:
        body = json.dumps(n).encode("utf-8")
        why = ""
        for attempt in range(self.cfg.retries + 1):
            if attempt:
                await asyncio.sleep(min(30.0, 2.0 ** (attempt - 1)))
            try:
                code = await post_json(self.cfg.url, body, self.cfg.timeout_s)
            except (TimeoutError, OSError, ValueError) as exc:
                why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                continue
            if 200 <= code < 300:
                self.delivered += 1
                return
            why = f"HTTP status {code}"
        self._failed(n, f"{why} (after {self.cfg.retries + 1} attempts)")

    async def run(self) -> None:
        """Send the queued notifications until cancelled."""
        while True:
            while self._queue:
                await self._deliver(self._queue.popleft())
            self._wake.clear()
            await self._wake.wait()

    async def drain(self, timeout_s: float) -> None:
        """Send what is queued, for at most ``timeout_s`` (at the monitor's stop)."""
        with contextlib.suppress(asyncio.TimeoutError):
            await asyncio.wait_for(self._drain(), timeout=timeout_s)

    async def _drain(self) -> None:
        while self._queue:
            await self._deliver(self._queue.popleft())
