"""The monitor's store writer: commits on a thread of their own, in order, off the event loop.

A commit is one :meth:`Store.transaction` (SQLite synced, Parquet parts synced and
renamed), a few milliseconds of waiting for the disk each. On the asyncio loop that
waiting holds up everything else: the OPC UA notifications queue up and the next
windows' status is shown late. :class:`StoreWriter` runs the commits on one thread
with its own connection to the store, taking them from a bounded queue in the order
they were handed over, so that a valve's commits are written in order (and an
operator's action, queued behind them, sees them written). Each commit is the same
transaction as before: a kill at any moment leaves the store at its last committed
transaction, which is where the monitor resumes.

* A full queue is backpressure: :meth:`StoreWriter.submit` without ``block`` refuses
  the job, and the caller keeps its windows in memory (the service logs that the
  writer is behind, and how long it took to catch up); nothing is dropped.
* The first failing commit (a full disk, a read-only store, ...) stops the writer: the
  job's transaction is rolled back, :attr:`StoreWriter.error` says what happened in one
  line, and every later job fails with that error without touching the store.
* :meth:`StoreWriter.close` writes everything queued, then stops the thread.
"""

from __future__ import annotations

import concurrent.futures
import logging
import os
import queue
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..._errors import ValvewatchError
from ._compact import Compaction, finished_days, today_utc
from ._store import Store
from ._windows import WINDOWS

__all__ = ["DayCompactor", "StoreWriteError", "StoreWriter"]

logger = logging.getLogger(__name__)


class StoreWriteError(ValvewatchError):
    """The store could not be written (the monitor stops; a restart resumes from it)."""


_Job = tuple[Callable[[Store], Any], "concurrent.futures.Future[Any]", str]


class StoreWriter:
    """A thread that runs store jobs in order (see the module's description).

    Parameters
    ----------
    path : str or path-like
        The store directory (it must exist: the monitor's own :class:`Store` creates it).
    max_queued : int
        Jobs waiting at most; :meth:`submit` without ``block`` refuses one more.
    """

    def __init__(self, path: str | os.PathLike[str], *, max_queued: int = 1024) -> None:
        if max_queued < 1:
            raise ValueError(f"max_queued must be at least 1, got {max_queued}")
        self.path = Path(path)
        self.max_queued = int(max_queued)
        self.error: StoreWriteError | None = None
        self.written = 0
        self._q: queue.Queue[_Job | None] = queue.Queue(maxsize=self.max_queued)
        self._opened = threading.Event()
        self._open_error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="store-writer", daemon=True)
        self._behind_since: float | None = None

    def start(self) -> StoreWriter:
        """Open the store's connection on the writer's thread and start taking jobs."""
        self._thread.start()
        self._opened.wait()
        if self._open_error is not None:
            raise self._open_error
        return self

    @property
    def queued(self) -> int:
        """Jobs waiting (approximately: the thread may be taking one now)."""
        return self._q.qsize()

    def full(self) -> bool:
        """Whether :meth:`submit` without ``block`` would refuse a job now."""
        return self._q.full()

    def note_full(self) -> None:
        """Log, once per episode, that commits wait in memory because the queue is full."""
        if self._behind_since is None:
            self._behind_since = time.monotonic()
            logger.warning(
                "monitor: the store writer is behind (%d commits queued); windows wait in "
                "memory until it catches up",
                self.queued,
            )

    def note_caught_up(self) -> None:
        """Log the end of such an episode, once nothing is queued."""
        if self._behind_since is not None and self.queued == 0:
            logger.info(
                "monitor: the store writer caught up after %.1f s",
                time.monotonic() - self._behind_since,
            )
            self._behind_since = None

    def submit(
        self, fn: Callable[[Store], Any], *, what: str = "", block: bool = False
    ) -> concurrent.futures.Future[Any] | None:
        """Queue ``fn(store)``; return its future, or None when the queue is full.

        ``what`` names the job in an error message (for example the valve). With
        ``block`` the call waits for room instead of refusing.
        """
        fut: concurrent.futures.Future[Any] = concurrent.futures.Future()
        if self.error is not None:
            fut.set_exception(self.error)
            return fut
        try:
            self._q.put((fn, fut, what), block=block)
        except queue.Full:
            return None
        return fut

    def close(self, timeout: float | None = None) -> None:
        """Write everything queued, then stop the thread (wait at most ``timeout`` s)."""
        if not self._thread.is_alive():
            return
        self._q.put(None)
        self._thread.join(timeout)

    def _run(self) -> None:
        try:
            store = Store(self.path)
        except BaseException as exc:
            self._open_error = exc
            self._opened.set()
            return
        self._opened.set()
        try:
            while True:
                job = self._q.get()
                if job is None:
                    return
                self._do(store, *job)
        finally:
            store.close()

    def _do(
        self,
        store: Store,
        fn: Callable[[Store], Any],
        fut: concurrent.futures.Future[Any],
        what: str,
    ) -> None:
        if self.error is not None:
            fut.set_exception(self.error)
            return
        try:
            result = fn(store)
        except Exception as exc:
            if isinstance(exc, ValvewatchError):  # it names the store already
                head = f"{exc} ({what or 'commit'})"
            else:
                msg = f"{type(exc).__name__}: {exc}"
                head = f"store {self.path} cannot be written ({what or 'commit'}: {msg})"
            self.error = StoreWriteError(
                f"{head}; nothing after its last commit is recorded, and a restart resumes "
                "from there"
            )
            logger.debug("%s", self.error)  # the service raises it: reported once
            fut.set_exception(self.error)
            return
        self.written += 1
        fut.set_result(result)


class DayCompactor:
    """Compacts the monitor's finished valve-days on the writer's thread, when it is idle.

    :meth:`step` (called at every flush) lists, at the first call and at each UTC day
    rollover, the valves with a finished day of more than one part, and hands one
    valve's compaction at a time to the writer when its queue is empty, so commits
    never wait long behind it. A compaction that fails is logged and left for the next
    rollover (the store is unchanged by it, see :mod:`._compact`).
    """

    def __init__(self, writer: StoreWriter, valves: list[str]) -> None:
        self.writer = writer
        self.valves = valves
        self.compacted: list[Compaction] = []
        self._today: str | None = None
        self._todo: list[str] = []
        self._running: concurrent.futures.Future[Any] | None = None

    def step(self, now: float) -> None:
        if self._running is not None:
            if not self._running.done():
                return
            if self._running.exception() is None:
                self.compacted += self._running.result() or []
            self._running = None
        today = today_utc(now)
        if today != self._today:
            self._today = today
            found = finished_days(self.writer.path / WINDOWS, self.valves, today)
            self._todo = sorted({v for v, _ in found})
        if self._todo and self.writer.queued == 0:
            valve = self._todo.pop(0)
            self._running = self.writer.submit(
                lambda store: _compact_valve(store, valve, today), what=f"compaction of {valve}"
            )


def _compact_valve(store: Store, valve: str, before: str) -> list[Compaction]:
    try:
        done = store.compact([valve], before=before)
    except Exception as exc:  # the store is as before: try again at the next rollover
        logger.warning("monitor: cannot compact the windows of %s: %s", valve, exc)
        return []
    for c in done or []:
        logger.info("monitor: compacted %s %s: %d parts into one", c.valve, c.day, c.parts)
    return done or []
