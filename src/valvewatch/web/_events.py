"""``GET /api/events``: server-sent events when the data change, and a server that ends them.

The stream (``text/event-stream``) starts with ``retry`` and a ``hello`` event, sends a
``change`` event (data ``{"changes": N}``) each time the store or results directory
changed, a ``: heartbeat`` comment after ``heartbeat_s`` without one, and a ``bye``
event when the server stops. The pages fetch what they show from the JSON endpoints
when told; a refused stream (503: too many open) leaves them polling.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

from starlette.requests import Request
from starlette.responses import Response, StreamingResponse

from ..report import dumps
from ._watch import EventHub, TooManyStreams

__all__ = ["closing_server", "events_endpoint"]


def events_endpoint(hub: EventHub, check: Callable[[Request], object]) -> Callable[[Request], Any]:
    """The handler of ``/api/events`` over ``hub``; ``check`` validates the query."""

    async def events(request: Request) -> Response:
        check(request)
        try:
            stream = await hub.open()
        except TooManyStreams as exc:
            body = dumps({"error": str(exc), "status": 503}, indent=None)
            return Response(body, 503, media_type="application/json")
        headers = {"cache-control": "no-store", "x-accel-buffering": "no"}
        return StreamingResponse(stream, media_type="text/event-stream", headers=headers)

    return events


def closing_server(
    config: Any,
    hub: EventHub,
    *,
    signals: bool = True,
    on_start: Callable[[Any], object] | None = None,
) -> Any:
    """A uvicorn server that ends the open event streams as soon as it is asked to stop.

    uvicorn waits for every response in progress before it stops; an open stream never
    ends by itself, so the signal handler (or :meth:`stop`) closes ``hub`` first. With
    ``signals`` false the server leaves SIGINT and SIGTERM to its caller (the monitor).
    ``on_start(server)`` is called once it listens (its sockets are ``server.servers``);
    :meth:`address` then gives the host and port it is bound to.
    """
    import uvicorn

    class Closing(uvicorn.Server):
        async def startup(self, sockets: Any = None) -> None:
            await super().startup(sockets=sockets)
            if on_start is not None and not self.should_exit:
                on_start(self)

        def address(self) -> tuple[str, int]:
            """The (host, port) of its first listening socket."""
            sock = self.servers[0].sockets[0]
            h, p = sock.getsockname()[:2]
            return str(h), int(p)

        def handle_exit(self, sig: int, frame: FrameType | None) -> None:
            hub.close()
            super().handle_exit(sig, frame)

        def stop(self) -> None:
            hub.close()
            self.should_exit = True

        @contextlib.contextmanager
        def capture_signals(self) -> Iterator[None]:
            if signals:
                with super().capture_signals():
                    yield
            else:
                yield

    return Closing(config)
