"""uvicorn's HTTP/1.1 protocol, with a deadline for each request's head.

uvicorn closes a keep-alive connection that stays silent for ``timeout_keep_alive``, but
a client that sends a byte now and then keeps it, and a new connection that sends
nothing, or its headers one byte at a time, is held for as long as the client likes: a
few hundred such connections hold the server's sockets. :func:`timed_protocol` gives a
protocol class whose connections must deliver a whole request head within
``head_timeout_s`` of opening, or of the end of the previous response; one that does not
is closed. A request whose head has arrived is the application's (the actions bound the
time their bodies may take).
"""

from __future__ import annotations

import asyncio
from typing import Any

from uvicorn.protocols.http.h11_impl import H11Protocol

__all__ = ["timed_protocol"]


class _TimedH11(H11Protocol):
    head_timeout_s = 10.0
    _head_deadline: asyncio.TimerHandle | None = None

    def _arm(self) -> None:
        self._disarm()
        self._head_deadline = self.loop.call_later(self.head_timeout_s, self._head_overdue)

    def _disarm(self) -> None:
        if self._head_deadline is not None:
            self._head_deadline.cancel()
            self._head_deadline = None

    def _head_overdue(self) -> None:
        self._head_deadline = None
        busy = self.cycle is not None and not self.cycle.response_complete
        if not busy and not self.transport.is_closing():
            self.transport.close()

    def connection_made(self, transport: Any) -> None:
        super().connection_made(transport)
        self._arm()

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if not self.transport.is_closing():
            self._arm()


def timed_protocol(head_timeout_s: float) -> type[asyncio.Protocol]:
    """An HTTP/1.1 protocol class for ``uvicorn.Config(http=...)`` whose connections must
    send a request's head within ``head_timeout_s`` seconds."""
    if not head_timeout_s > 0:
        raise ValueError(f"head_timeout_s must be positive, got {head_timeout_s!r}")
    return type("TimedH11Protocol", (_TimedH11,), {"head_timeout_s": float(head_timeout_s)})
