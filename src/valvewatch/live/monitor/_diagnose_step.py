"""The monitor's diagnosis step: faulty windows diagnosed off the event loop, never dropped
for time.

Each flush hands the monitors' undiagnosed windows to one worker thread, the windows that
raised an alarm first (:meth:`ValveMonitor.diagnosis_order`), at most ``limit`` in the
worker at a time, and waits for them at most ``timeout_s``. A diagnosis not done by then
stays in the worker and is taken at a later flush: its window is committed meanwhile as
"diagnosis coming" and queued in its monitor, and the diagnosis, when it is done, is
journaled (a ``diagnosed`` row for the window that raised the alarm, which the alarm
then shows). Only a monitor's queue bound (:data:`~valvewatch.live.monitor._monitor.MAX_QUEUED`)
gives up windows, the oldest that did not raise the alarm, journaled.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
from collections.abc import Sequence

from ._diagnosis import WindowDiagnosis, not_diagnosed
from ._judging import PendingWindow
from ._monitor import ValveMonitor

__all__ = ["DiagnosisQueue"]


class DiagnosisQueue:
    """The diagnoses handed to the worker and not yet taken, across flushes.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        The worker (one thread: a diagnosis holds the interpreter for most of its time).
    limit : int
        Diagnoses in the worker at a time, at most.
    """

    def __init__(self, pool: concurrent.futures.Executor, *, limit: int) -> None:
        self.pool = pool
        self.limit = int(limit)
        self._running: dict[
            int, tuple[ValveMonitor, PendingWindow, asyncio.Future[WindowDiagnosis]]
        ]
        self._running = {}

    @property
    def running(self) -> int:
        """Diagnoses in the worker now."""
        return len(self._running)

    def _take_done(self) -> int:
        n = 0
        for key, (m, pw, f) in list(self._running.items()):
            if not f.done():
                continue
            del self._running[key]
            exc = None if f.cancelled() else f.exception()
            d = f.result() if exc is None and not f.cancelled() else None
            m.set_diagnosis(pw, d if d is not None else not_diagnosed(f"diagnosis failed: {exc!r}"))
            n += 1
        return n

    async def step(self, monitors: Sequence[ValveMonitor], *, timeout_s: float) -> int:
        """Take the diagnoses done, hand over the next ones, wait at most ``timeout_s``
        for those in the worker; return how many were taken."""
        n = self._take_done()
        loop = asyncio.get_running_loop()
        todo = sorted(
            ((rank, i, m, pw) for i, m in enumerate(monitors) for rank, pw in m.diagnosis_order()),
            key=lambda x: (x[0], x[1]),
        )
        for _rank, _i, m, pw in todo:
            if len(self._running) >= self.limit:
                break
            if id(pw) in self._running:
                continue
            self._running[id(pw)] = (m, pw, loop.run_in_executor(self.pool, m.diagnose, pw))
        if self._running:
            futs = [f for _m, _pw, f in self._running.values()]
            await asyncio.wait(futs, timeout=timeout_s)
        return n + self._take_done()
