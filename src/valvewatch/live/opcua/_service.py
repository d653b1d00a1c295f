"""The monitor service: OPC UA in, one :class:`ValveMonitor` per valve, the store (needs asyncua).

One asyncio loop runs:

* the **source**: one OPC UA client and one subscription for all the valves' signals
  (publishing interval ``publishing_interval_s``, default the smallest ``dt``, at most
  0.1 s; every sample with its source time stamp and status); when the server goes away
  (a failed health read, any client error) it reconnects with exponential backoff
  (``reconnect_min_s`` doubling up to ``reconnect_max_s``) and journals it for every valve;
* the **flush**: as soon as a valve's window can complete (else every ``flush_s``) the
  valves due resample what arrived and run their detectors together (their predictors'
  free runs in one call, :func:`process_many`), and the new windows' status is shown,
  in the order the windows ended; verdicts, alarm, NE 107 status and state are
  committed, a transaction per valve, once a flush judges no more windows (at most
  ``flush_s`` later: a burst of
  windows ending together is judged before the writer competes with it for the
  interpreter); a valve is ``stale`` when no sample with a new source time stamp has
  arrived for ``stale_after_s`` (wall clock) or a signal's value is frozen (the same
  value for longer than ``frozen_after_s`` of source time, see :class:`ValveMonitor`),
  and ``missing`` while the source is disconnected (NE 107 Failure either way); a
  sample stamped more than ``max_ahead_s`` ahead of the monitor's clock is refused
  (see :class:`ValveMonitor`), and a valve whose samples are all refused so is
  ``clock_ahead`` instead of stale (Failure, with that reason);
* the **diagnosis**: between processing and committing, each flush diagnoses the
  windows judged faulty (:mod:`valvewatch.live.monitor._diagnosis`) in one worker thread,
  the windows that raised an alarm first, at most :data:`MAX_DIAGNOSES` in the worker at
  a time, waiting for them at most ``max(2, flush_s)`` s; a window not diagnosed by then
  is committed as "diagnosis coming" and diagnosed at a later flush, the alarm updated
  when it is done (:mod:`valvewatch.live.monitor._diagnose_step`); a diagnosis that fails
  is committed with the reason, and monitoring goes on;
* the **server** (with ``[server] endpoint``): the monitor's own OPC UA server
  (:class:`MonitorServer`), whose variables change with a valve's window, alarm or
  status, and whose methods go through :func:`apply_and_read` as ``valvewatch alarms``;
* the **store writer** (:class:`StoreWriter`), a thread with its own store connection
  that writes the commits handed to it, in order, so the loop never waits for the disk;
  with its bounded queue full, valves keep their windows for a later flush (logged,
  never dropped); a failed commit (a full disk, a read-only store) stops the service
  with :class:`StoreWriteError`, one line, the store at its last transaction; when
  idle it compacts each finished valve-day's window parts into one file (at start and
  at every UTC day rollover, :class:`DayCompactor`);
* a clean stop on SIGINT / SIGTERM (or a stop event): a last flush, every queued
  commit written, then the server and the store are closed.
"""

from __future__ import annotations

import asyncio
import collections
import concurrent.futures
import contextlib
import functools
import logging
import math
import signal
import time
from collections.abc import Callable
from typing import Any

from asyncua import Client, Node, ua

from ..._errors import ValvewatchError
from ..config import MonitorConfig
from ..monitor import CommitResult, DiagnosisQueue, ValveMonitor, process_many, raises
from ..store import (
    DIAGNOSED,
    DayCompactor,
    Store,
    StoreWriter,
    WindowRecord,
    apply_and_read,
    transition_notification,
)
from . import _heap
from ._client import SampleHandler, resolve_signals, subscribe_every_sample
from ._security import secure_client
from ._server import MonitorServer, PublishedStatus
from ._webhook import Webhook

__all__ = ["MonitorService"]

logger = logging.getLogger(__name__)

#: Longest wall-clock time between two runs of a valve's detector, s.
_PROCESS_EVERY_S = 30.0
#: Faulty windows in the diagnosis worker at a time, at most.
MAX_DIAGNOSES = 20


class MonitorService:
    """Watch a plant's valves over OPC UA.

    Parameters
    ----------
    config : MonitorConfig
    on_windows : callable, optional
        Called with ``(valve, records, transitions)`` after each commit that wrote
        something (the CLI prints alarms with it).
    on_published : callable, optional
        Called with ``(valve, status, wall_time)`` after the monitor's OPC UA server
        shows a new status of ``valve`` (``wall_time``: Unix s, after the write).
    max_queued : int, optional
        Commits the store writer holds at most before the monitor keeps windows back
        (default: four per valve, at least 256).
    """

    def __init__(
        self,
        config: MonitorConfig,
        *,
        on_windows: Callable[[str, list[WindowRecord], list[Any]], None] | None = None,
        on_published: Callable[[str, PublishedStatus, float], None] | None = None,
        max_queued: int | None = None,
    ) -> None:
        self.cfg = config
        self.on_windows = on_windows
        self.on_published = on_published
        self.server: MonitorServer | None = None
        self._last_record: dict[str, WindowRecord] = {}
        self._published: dict[str, PublishedStatus] = {}
        self.connected = False
        self.connects = 0
        self.store: Store | None = None
        self.monitors: dict[str, ValveMonitor] = {}
        self._by_node: dict[str, tuple[str, str]] = {}
        self._last_arrival: dict[str, float] = {}
        self._processed: dict[str, float] = {}
        self._problem: dict[str, str | None] = {}
        self._commit_from = 0
        self.max_queued = max_queued
        self.writer: StoreWriter | None = None
        self.compactor: DayCompactor | None = None
        self._writing: collections.deque[tuple[str, concurrent.futures.Future[Any]]] = (
            collections.deque()
        )
        self._dirty: set[str] = set()  # valves whose shown status may have changed
        self._stop = asyncio.Event()
        self._wake = asyncio.Event()  # set when a valve's window can complete
        self._started = time.monotonic()
        self._diag_pool: concurrent.futures.ThreadPoolExecutor | None = None
        self._diag_queue: DiagnosisQueue | None = None
        self.webhook: Webhook | None = None

    def stop(self) -> None:
        """Ask the service to stop (safe from a signal handler)."""
        self._stop.set()
        self._wake.set()

    # --- samples ---------------------------------------------------------------------

    def _on_sample(self, node: Node, val: Any, dv: ua.DataValue) -> None:
        key = self._by_node.get(node.nodeid.to_string())
        if key is None:
            return
        valve, sig = key
        ts = dv.SourceTimestamp or dv.ServerTimestamp
        if ts is None:
            return
        good = dv.StatusCode is None or dv.StatusCode.is_good()
        try:
            value = float(val)
        except (TypeError, ValueError):
            value, good = math.nan, False
        m = self.monitors[valve]
        if m.add(sig, ts.timestamp(), value, good, now=time.time()):
            # only a sample with a new source time stamp counts: a server that sends
            # the same time stamp again and again is stale
            self._last_arrival[valve] = time.monotonic()
            if not self._wake.is_set() and m.due():
                self._wake.set()  # a window is complete: judge it now, not at the next flush

    # --- the source ------------------------------------------------------------------

    async def _source(self) -> None:
        src = self.cfg.source
        delay = src.reconnect_min_s
        dt_min = min(v.dt for v in self.cfg.valves)
        while not self._stop.is_set():
            # asyncua's own watchdog drops the connection when a health read takes longer
            # than its interval; under load that is not a lost server, so give it time
            client = Client(
                src.endpoint, timeout=src.timeout_s, watchdog_intervall=max(5.0, src.timeout_s)
            )
            try:
                await secure_client(client, src)  # an untrusted server: ValvewatchError
                await client.connect()
                try:
                    self._by_node.clear()
                    nodes = await resolve_signals(client, self.cfg.valves, src, self._by_node)
                    # the server holds samples up to one publishing interval: short enough
                    # that a window's status follows its last sample within a second
                    pub_s = src.publishing_interval_s or min(dt_min, 0.1)
                    sub = await client.create_subscription(
                        max(10.0, 1000 * pub_s), SampleHandler(self._on_sample)
                    )
                    await subscribe_every_sample(
                        sub, nodes, sampling_interval_ms=0.0, queue_size=10_000
                    )
                    self.connected = True
                    self.connects += 1
                    _heap.settle()  # the long-lived objects out of the collector's passes
                    delay = src.reconnect_min_s
                    logger.info("monitor: subscribed to %d signals on %s", len(nodes), src.endpoint)
                    while not self._stop.is_set():
                        await asyncio.wait_for(
                            client.nodes.server_state.read_value(), timeout=src.timeout_s
                        )
                        with contextlib.suppress(asyncio.TimeoutError):
                            await asyncio.wait_for(self._stop.wait(), timeout=1.0)
                finally:
                    with contextlib.suppress(Exception):
                        await asyncio.wait_for(client.disconnect(), timeout=2.0)
            except ValvewatchError:
                raise
            except asyncio.CancelledError:
                raise
            except Exception as exc:
                if self.connected:
                    self._journal_all("source_lost", f"lost {src.endpoint}: {exc!r}")
                else:
                    logger.warning("monitor: cannot reach %s (%s)", src.endpoint, _why(exc))
                self.connected = False
                with contextlib.suppress(asyncio.TimeoutError):
                    await asyncio.wait_for(self._stop.wait(), timeout=delay)
                delay = min(2 * delay, src.reconnect_max_s)
            else:
                self.connected = False

    def _journal_all(self, event: str, cause: str) -> None:
        logger.warning("monitor: %s", cause)
        for m in self.monitors.values():
            m.note(time.time(), event, cause)

    # --- flushing --------------------------------------------------------------------

    def flush(self, *, force: bool = False) -> None:
        """Process every valve, diagnose its faulty windows here, then commit (within the
        time budget, or all with ``force``)."""
        self.process(force=force)
        for m in self.monitors.values():
            m.diagnose_pending()
        self.commit(force=force)

    async def diagnose(self) -> int:
        """Diagnose the pending faulty windows in the worker thread (see the module notes).

        Returns how many diagnoses were taken; those not done in time stay in the
        worker and are taken at a later flush (their windows queued meanwhile).
        """
        if self._diag_queue is None:
            self._diag_pool = concurrent.futures.ThreadPoolExecutor(1, "valvewatch-diagnosis")
            self._diag_queue = DiagnosisQueue(self._diag_pool, limit=MAX_DIAGNOSES)
        return await self._diag_queue.step(
            list(self.monitors.values()), timeout_s=max(2.0, self.cfg.flush_s)
        )

    def process(self, *, force: bool = False) -> int:
        """Run the detectors that have a window to judge; note each valve's signal problem.

        The valves due are judged together (:func:`process_many`: their predictors'
        free runs in one call, the same verdicts as one by one). Returns the number of
        windows judged.
        """
        now_m, now = time.monotonic(), time.time()
        # the detector costs time per call, not per sample: run it when a window can
        # complete, and every 30 s to trim the samples kept and note gaps
        due = [
            v.name
            for v in self.cfg.valves
            if force
            or self.monitors[v.name].due()
            or now_m - self._processed.get(v.name, 0.0) > _PROCESS_EVERY_S
        ]
        judged = 0
        for name, n in zip(due, process_many([self.monitors[d] for d in due]), strict=True):
            if n:
                judged += n
                self._dirty.add(name)
            self._processed[name] = now_m
        for v in self.cfg.valves:
            problem = self._signal_problem(v.name, v.stale_after_s, now_m, now)
            if self._problem.get(v.name, "") != problem:
                self._problem[v.name] = problem
                self._dirty.add(v.name)
        return judged

    def _signal_problem(
        self, name: str, stale_after_s: float, now_m: float, now: float
    ) -> str | None:
        """What is wrong with ``name``'s signals now (None: nothing)."""
        m = self.monitors[name]
        if self._stop.is_set():
            # stopping is not a signal failure, nor its end: keep the last status
            return self._problem.get(name)
        if not self.connected:
            return "missing"
        if m.frozen or now_m - self._last_arrival.get(name, self._started) > stale_after_s:
            # no sample taken for a while: because every one is stamped ahead?
            ahead = m.last_ahead is not None and now - m.last_ahead < stale_after_s
            return "clock_ahead" if ahead and not m.frozen else "stale"
        return None

    def commit(self, *, force: bool = False) -> int:
        """Hand valves' commits to the store writer, in turn; return how many were handed.

        Each is one store transaction (synced), written on the writer's thread; the
        monitor takes the stored alarm when it is written. With the writer's queue full
        the valves left keep their windows for a later flush, round robin (logged, never
        dropped). With ``force`` (at the end) every valve is handed over, waiting for
        room. Without a running writer the commits are written here.
        """
        assert self.store is not None
        self._take_results()
        names = [v.name for v in self.cfg.valves]
        start = self._commit_from % len(names)
        end = time.monotonic() + max(0.1, 0.5 * self.cfg.flush_s)
        wrote = 0
        w = self.writer
        for i in range(len(names)):
            name = names[(start + i) % len(names)]
            m = self.monitors[name]
            problem = self._problem.get(name)
            if not force and m.needs_commit(problem):
                if time.monotonic() > end or (w is not None and w.full()):
                    self._commit_from = start + i  # the next flush starts here
                    if w is not None and w.full():
                        w.note_full()
                    break
            wrote += self._hand_over(name, force=force)
        else:
            if w is not None:
                w.note_caught_up()
        return wrote

    def _hand_over(self, name: str, *, force: bool = False) -> bool:
        """Hand ``name``'s commit to the writer (write it without one); False: none due."""
        assert self.store is not None
        m = self.monitors[name]
        prepared = m.prepare_commit(
            signal_problem=self._problem.get(name), now=time.time(), force=force
        )
        if prepared is None:
            return False
        job, last = prepared
        self._dirty.add(name)
        if last is not None:
            self._last_record[name] = last
        if self.writer is None:
            self._committed(job.run(self.store))
            return True
        fut = self.writer.submit(job.run, what=f"valve {name}", block=True)
        assert fut is not None  # a blocking submit always queues
        self._writing.append((name, fut))
        return True

    def _take_results(self) -> None:
        """Take the commits the writer has written, in order; raise its error if it failed."""
        while self._writing and self._writing[0][1].done():
            _name, fut = self._writing.popleft()
            exc = fut.exception()
            if exc is not None:
                raise exc
            self._committed(fut.result())
        if self.writer is not None and self.writer.error is not None:
            raise self.writer.error

    def _committed(self, result: CommitResult) -> None:
        m = self.monitors[result.valve]
        m.committed(result)
        self._dirty.add(result.valve)
        if self.on_windows is not None and (result.records or result.transitions):
            self.on_windows(result.valve, result.records, result.transitions)
        if self.webhook is not None:
            for t in result.transitions:
                if raises(t) or t.event == DIAGNOSED:
                    n = transition_notification(result.valve, t, result.alarm, m.status.key)
                    self.webhook.send(n)

    async def _flusher(self) -> None:
        held: float | None = None  # since when commits wait for a burst of windows to end
        while not self._stop.is_set():
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(self._wake.wait(), timeout=self.cfg.flush_s)
            self._wake.clear()
            judged = self.process()
            await self.publish()  # the new windows' status, before the store has it
            now = time.monotonic()
            if judged and not self._stop.is_set():
                held = now if held is None else held
                if now - held < self.cfg.flush_s:
                    # more windows of the same burst may be on their way: the writer's
                    # transactions would slow their detectors down, so commit when the
                    # detectors are idle (at most flush_s later)
                    continue
            held = None
            await self.diagnose()
            self.commit()
            await self.publish()  # an operator's change from the command line
            if self.compactor is not None:
                self.compactor.step(time.time())

    # --- the monitor's own server --------------------------------------------------------

    def published_status(self, valve: str) -> PublishedStatus:
        """What the monitor's server shows for ``valve`` now (pending windows included)."""
        m = self.monitors[valve]
        alarm, status, reasons, r = m.alarm, m.status, m.reasons, self._last_record.get(valve)
        if m.pending:
            alarm, status, reasons, last = m.preview(self._problem.get(valve))
            r = last or r
        return PublishedStatus(
            status=status,
            reasons=reasons,
            alarm_state=alarm.state.value,
            score=None if r is None else r.score,
            threshold=None if r is None else r.threshold,
            residual_rms_pct=None if r is None else r.residual_rms_pct,
            last_window_end=None if r is None else r.end_time,
            diagnosis="" if alarm.state.value == "normal" else m.diagnosis_text,
        )

    async def publish(self, *, force: bool = False) -> int:
        """Write every valve whose shown status changed to the server; return how many."""
        if self.server is None:
            return 0
        shown: list[tuple[str, PublishedStatus]] = []
        for v in self.cfg.valves:
            if not force and v.name not in self._dirty:
                continue  # nothing it is shown from has changed
            self._dirty.discard(v.name)
            st = self.published_status(v.name)
            if force or self._published.get(v.name) != st:
                shown.append((v.name, st))
        # in the order the windows ended (a status with no window first; a stable sort:
        # valves whose windows ended together in the configuration's order)
        shown.sort(key=_window_end)
        for name, st in shown:
            await self.server.publish(name, st, force=force)
            self._published[name] = st
            if self.on_published is not None:
                self.on_published(name, st, time.time())
        return len(shown)

    async def _operator_action(
        self, valve: str, action: str, duration_s: float | None, by: str = "OPC UA"
    ) -> str:
        """An OPC UA method call: the same action as ``valvewatch alarms``, then shown."""
        assert self.store is not None
        # the windows shown but not yet committed first (diagnosed), so the action sees them
        m = self.monitors[valve]
        if m.undiagnosed():
            await self.diagnose()
        self._hand_over(valve)
        act = functools.partial(
            apply_and_read,
            valve=valve,
            action=action,
            now=time.time(),
            duration_s=duration_s,
            by=by,
        )
        if self.writer is None:
            out = act(self.store)
        else:  # behind the commits already handed over, so it sees them written
            fut = self.writer.submit(act, what=f"{action} of {valve}", block=True)
            assert fut is not None
            out = await asyncio.wrap_future(fut)
        if isinstance(out, ValvewatchError):
            raise out
        res, st = out
        self._take_results()  # the commits queued before it, so they do not undo it here
        trans = res.journaled
        assert st is not None  # apply_action refuses a valve the store does not know
        m.alarm, m.status, m.reasons = st.alarm, st.status, st.reasons
        self._dirty.add(valve)
        for t in trans:
            logger.info("monitor: %s %s over OPC UA: %s", valve, action, t.cause)
        if trans and self.on_windows is not None:
            self.on_windows(valve, [], list(trans))
        await self.publish()
        return st.alarm.state.value

    async def run(self, *, handle_signals: bool = True) -> None:
        """Run until :meth:`stop` (or SIGINT / SIGTERM); flush and close the store at the end."""
        self.store = Store(self.cfg.store_path, create=True, monitor=True)
        self._started = time.monotonic()
        loop = asyncio.get_running_loop()
        installed = []
        try:
            for v in self.cfg.valves:
                self.monitors[v.name] = ValveMonitor(v, self.store.state(v.name), now=time.time())
            n = self.max_queued or max(256, 4 * len(self.cfg.valves))
            self.writer = StoreWriter(self.cfg.store_path, max_queued=n).start()
            self.compactor = DayCompactor(self.writer, [v.name for v in self.cfg.valves])
            if self.cfg.server_endpoint is not None:
                self.server = MonitorServer(
                    self.cfg.server_endpoint,
                    [v.name for v in self.cfg.valves],
                    on_action=self._operator_action,
                    config=self.cfg.server,
                )
                await self.server.start()
                await self.publish(force=True)
            if handle_signals:
                for sig in (signal.SIGINT, signal.SIGTERM):
                    with contextlib.suppress(NotImplementedError, RuntimeError):
                        loop.add_signal_handler(sig, self.stop)
                        installed.append(sig)
            tasks: list[asyncio.Future[Any]] = [
                asyncio.ensure_future(self._source()),
                asyncio.ensure_future(self._flusher()),
            ]
            hook = self._start_webhook()
            stopper: asyncio.Future[Any] = asyncio.ensure_future(self._stop.wait())
            done, _ = await asyncio.wait([*tasks, stopper], return_when=asyncio.FIRST_COMPLETED)
            self._stop.set()
            for t in tasks:
                if not t.done():
                    with contextlib.suppress(asyncio.TimeoutError, asyncio.CancelledError):
                        await asyncio.wait_for(t, timeout=5.0)
            for t in done:
                if t is not stopper and t.exception() is not None:
                    raise t.exception()  # type: ignore[misc]
            self.flush(force=True)  # everything to the writer ...
            await self._close_writer()  # ... and written
            self._take_results()
            await self.publish()
            await self._stop_webhook(hook)
        finally:
            for sig in installed:
                loop.remove_signal_handler(sig)
            if self.server is not None:
                with contextlib.suppress(Exception):
                    await asyncio.wait_for(self.server.stop(), timeout=5.0)
            if self._diag_pool is not None:
                self._diag_pool.shutdown(wait=True, cancel_futures=True)
            await self._close_writer()
            self.store.close()
            _heap.release()

    def _start_webhook(self) -> asyncio.Task[None] | None:
        """The webhook's sending task, when ``[alarm] webhook`` is configured."""
        if self.cfg.webhook is None:
            return None

        def journal(valve: str, t: float, event: str, cause: str) -> None:
            if valve in self.monitors:
                self.monitors[valve].note(t, event, cause)
                self._wake.set()

        self.webhook = Webhook(self.cfg.webhook, journal)
        return asyncio.ensure_future(self.webhook.run())

    async def _stop_webhook(self, task: asyncio.Task[None] | None) -> None:
        """Stop the webhook's task; send what is queued, for at most its timeout."""
        if task is None or self.webhook is None:
            return
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
        # the store is closed by now: a failure here is only logged
        await self.webhook.drain(self.cfg.webhook.timeout_s if self.cfg.webhook else 5.0)

    async def _close_writer(self) -> None:
        """Let the writer write what is queued, then stop it (off the loop)."""
        if self.writer is not None:
            await asyncio.to_thread(self.writer.close)


_REFUSALS = {
    "BadUserAccessDenied": "the server refuses the monitor's user ([source] user, password)",
    "BadIdentityTokenRejected": "the server takes no session of the kind the monitor opens "
    "(anonymous, or [source] user)",
    "BadIdentityTokenInvalid": "the server refuses the monitor's user identity",
    "BadCertificateUntrusted": "the server does not trust the monitor's certificate: its "
    "administrator must trust [source] certificate",
    "BadSecurityChecksFailed": "the server refuses the monitor's certificate or security",
    "BadCertificateInvalid": "the server finds the monitor's certificate invalid",
}


def _window_end(shown: tuple[str, PublishedStatus]) -> float:
    """The end of the window a status shows (-inf: none), to show them in that order."""
    end = shown[1].last_window_end
    return -math.inf if end is None else end


def _why(exc: BaseException) -> str:
    """Why a connection failed, in words where the server refused the monitor."""
    name = type(exc).__name__
    return f"{_REFUSALS[name]}: {name}" if name in _REFUSALS else repr(exc)
