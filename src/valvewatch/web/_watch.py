"""Knowing when the data changed: a store's version probe, and the live-update streams.

:class:`StoreVersion` keeps one read connection to a store in a thread of its own
(SQLite connections stay in the thread that made them) and answers
:meth:`Store.data_version` through it: a number that changes whenever the monitor, an
operator's action or anything else commits. It costs a thread hop and one PRAGMA, so
readers may ask it on every request to decide whether their caches still hold.

:class:`EventHub` turns changes of a version (any hashable value: the store's data
version, a results directory's file stamps) into server-sent events for a bounded
number of open ``/api/events`` streams, with a heartbeat comment so proxies and the
browser see a live connection, and ends every stream when :meth:`EventHub.close` is
called (from the server's signal handler: uvicorn waits for open responses before it
stops, so without it an open page would hold up Ctrl-C).
"""

from __future__ import annotations

import asyncio
import json
import logging
import threading
from collections.abc import AsyncIterator, Callable, Hashable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..live import Store

__all__ = ["EventHub", "StoreVersion", "TooManyStreams"]

logger = logging.getLogger(__name__)


class StoreVersion:
    """``data_version`` of a store through one long-lived connection (thread-safe).

    Parameters
    ----------
    path : str or path-like
        The store directory.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="valvewatch-store-version")
        self._store: Store | None = None
        self._lock = threading.Lock()

    def _probe(self) -> int:
        if self._store is None:
            self._store = Store(self.path)
        return self._store.data_version()

    def __call__(self) -> int:
        """The store's data version now (a :class:`DataError` if it cannot be read)."""
        with self._lock:
            return self._pool.submit(self._probe).result()

    def close(self) -> None:
        """Close the connection and its thread."""

        def shut() -> None:
            if self._store is not None:
                self._store.close()
                self._store = None

        with self._lock:
            self._pool.submit(shut).result()
            self._pool.shutdown()


class TooManyStreams(Exception):
    """More live-update streams are open than :class:`EventHub` allows."""


def _event(name: str, data: object) -> bytes:
    return f"event: {name}\ndata: {json.dumps(data)}\n\n".encode()


class EventHub:
    """Server-sent events when ``version()`` changes, to at most ``max_clients`` streams.

    Parameters
    ----------
    version : callable
        Returns the data's version (any hashable value); called in a worker thread
        every ``watch_s`` while a stream is open.
    watch_s : float
        How often the version is looked at, s: the longest delay of an event.
    heartbeat_s : float
        A comment line is sent after this many seconds without an event.
    max_clients : int
        Streams open at once; one more is refused (:class:`TooManyStreams`).
    """

    def __init__(
        self,
        version: Callable[[], Hashable],
        *,
        watch_s: float = 0.5,
        heartbeat_s: float = 15.0,
        max_clients: int = 32,
    ) -> None:
        self.version = version
        self.watch_s = float(watch_s)
        self.heartbeat_s = float(heartbeat_s)
        self.max_clients = int(max_clients)
        self.clients = 0
        self.count = 0  # changes seen since the server started
        self._closing = threading.Event()
        # set (and replaced by a fresh one) at each change and at the stop: a stream waits
        # on the event of its moment. An Event has no lock, so a stream cancelled while it
        # waits (its client gone) leaves nothing half-acquired, as Condition.wait under
        # wait_for could in Python 3.11 ("Lock is not acquired" on a loaded machine)
        self._changed: asyncio.Event | None = None
        self._watcher: asyncio.Task[None] | None = None
        self._last: Hashable = None

    @property
    def closing(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closing.is_set()

    def close(self) -> None:
        """End every open stream within ``watch_s`` (safe from any thread or a signal)."""
        self._closing.set()

    async def _watch(self) -> None:
        loop = asyncio.get_running_loop()
        assert self._changed is not None
        while not self._closing.is_set() and self.clients > 0:
            await asyncio.sleep(self.watch_s)
            try:
                v = await loop.run_in_executor(None, self.version)
            except Exception as exc:  # a store briefly unreadable: say so, keep watching
                logger.warning("dashboard: live updates could not read the data: %s", exc)
                continue
            if v != self._last:
                self._last = v
                self.count += 1
                self._notify()
        self._notify()

    def _notify(self) -> None:
        """Wake every stream waiting now; later waits wait for the next change."""
        woken, self._changed = self._changed, asyncio.Event()
        if woken is not None:
            woken.set()

    async def open(self) -> AsyncIterator[bytes]:
        """Admit one stream and return its event source (:class:`TooManyStreams` if full)."""
        if self.clients >= self.max_clients:
            raise TooManyStreams(
                f"{self.clients} live-update streams are open, the most this server allows;"
                " the page falls back to polling"
            )
        if self._changed is None:
            self._changed = asyncio.Event()
        if self.clients == 0:
            self._last = await asyncio.get_running_loop().run_in_executor(None, self.version)
        self.clients += 1
        if self._watcher is None or self._watcher.done():
            self._watcher = asyncio.ensure_future(self._watch())
        return self._stream()

    async def _stream(self) -> AsyncIterator[bytes]:
        assert self._changed is not None
        seen = self.count
        try:
            yield b"retry: 3000\n" + _event("hello", {"changes": seen})
            while not self._closing.is_set():
                changed = self._changed
                if self.count == seen:  # else a change came while the last event was sent
                    try:
                        await asyncio.wait_for(changed.wait(), self.heartbeat_s)
                    except TimeoutError:
                        pass
                if self._closing.is_set():
                    break
                if self.count != seen:
                    seen = self.count
                    yield _event("change", {"changes": seen})
                else:
                    yield b": heartbeat\n\n"
            yield _event("bye", {"reason": "the server is stopping"})
        finally:
            self.clients -= 1

    async def aclose(self) -> None:
        """Close and wait for the watcher to end (the application's shutdown)."""
        self.close()
        if self._watcher is not None:
            await self._watcher
