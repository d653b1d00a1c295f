"""Run one job per valve over many valves: local worker processes, or a Dask cluster.

Locally, a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes
(default: the machine's cores) takes the valves one after another, many per process;
processes are forked from a clean server process (``forkserver``) that has the
library imported already. With a scheduler address the same jobs go to a Dask
distributed cluster (``pip install 'valvewatch[fleet]'``).

Inside every worker the BLAS thread pools are limited to one thread
(``threadpoolctl``), and so are numba's and Arrow's: the linear algebra of one valve
is small, and parallel valves that each spread over every core slow each other down
by orders of magnitude.

A job that raises is reported with its reason; it never stops the others. SIGTERM or
SIGINT stops a local run where it is (:func:`call_job`): the command passes its own on to
the workers, and a signal to the whole process group reaches them directly; each running
job is interrupted inside whatever it writes, so its temporary file is removed, and no
further job starts. Only
small results travel back; each worker holds one valve's data at a time, so memory
is bounded by the largest valve, times the number of workers.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from typing import Any

from .._errors import ParameterError, ValvewatchError
from .._validation import require
from .._workers import limit_threads, pool_context

__all__ = [
    "INSTALL_HINT",
    "FleetProgress",
    "JobOutcome",
    "default_workers",
    "resolve_scheduler",
    "run_jobs",
    "run_pending",
]

logger = logging.getLogger(__name__)

INSTALL_HINT = "pip install 'valvewatch[fleet]'"
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"

_DIED = "its worker process died (out of memory, killed, or it could not start)"


@dataclass(frozen=True)
class JobOutcome:
    """What became of one valve's job.

    ``state`` is ``"done"``, ``"skipped"`` (outputs complete and current) or
    ``"failed"`` (``reason`` says why); ``result`` is the job's summary (for a skipped
    job, the one its receipt kept); ``seconds`` is the job's own wall-clock time and
    ``cpu_seconds`` the processor time of its worker process meanwhile.
    """

    valve: str
    state: str
    reason: str | None = None
    result: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    cpu_seconds: float = 0.0


@dataclass(frozen=True)
class FleetProgress:
    """Progress of a fleet run, given to the progress callback after every valve.

    ``samples_per_s`` counts the samples of the valves run (not skipped) over the
    wall-clock time; ``eta_s`` extrapolates the mean time per valve run so far.
    """

    done: int
    total: int
    failed: int
    skipped: int
    samples: int
    elapsed_s: float
    samples_per_s: float
    eta_s: float | None
    last: JobOutcome

    def format(self) -> str:
        eta = "?" if self.eta_s is None else f"{self.eta_s:.0f} s"
        fail = f", {self.failed} failed" if self.failed else ""
        skip = f", {self.skipped} current (skipped)" if self.skipped else ""
        return (
            f"[{self.done}/{self.total}] {self.last.valve}: {self.last.state}"
            f"{': ' + self.last.reason if self.last.reason else ''}{fail}{skip}; "
            f"{self.samples_per_s:,.0f} samples/s, ETA {eta}"
        )


def default_workers() -> int:
    """The machine's cores (those this process may use)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return max(os.cpu_count() or 1, 1)


#: The address schemes of a Dask distributed scheduler.
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")
_ADDRESS = re.compile(
    r"^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+)"
    r"(?::(?P<port>\d{1,5}))?(?P<path>(?:/[A-Za-z0-9._-]+)*)/?$"
)


def check_scheduler(address: str, name: str = "scheduler") -> str:
    """``address`` when it is a scheduler address (``tcp://HOST:PORT``, or another of
    :data:`SCHEDULER_SCHEMES`); a :class:`ParameterError` naming ``name`` otherwise, at
    once (a client would wait out its connect timeout on a scheme it cannot dial)."""
    m = _ADDRESS.match(address) if isinstance(address, str) else None
    ok = (
        m is not None
        and (m["scheme"] or "tcp") in SCHEDULER_SCHEMES
        and (m["port"] is None or 0 < int(m["port"]) < 65536)
    )
    require(ok, name, "a Dask scheduler address, " + "|".join(SCHEDULER_SCHEMES)
            + "://HOST:PORT", address, owner=None)  # fmt: skip
    return address


def resolve_scheduler(scheduler: str | None) -> str | None:
    """The scheduler address: ``scheduler``, else ``$DASK_SCHEDULER_ADDRESS``, else None.

    Raises
    ------
    ParameterError
        The address is not one a Dask client can dial (``foo://bar``, a NUL, a port out
        of range); the variable's value is named by the variable.
    """
    if scheduler:
        return check_scheduler(scheduler)
    env = os.environ.get(SCHEDULER_ENV) or None
    return None if env is None else check_scheduler(env, SCHEDULER_ENV)


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, ValvewatchError):
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class JobTerminated(KeyboardInterrupt):
    """SIGTERM or SIGINT in a worker process while it runs a valve's job.

    Raised where the job is, so that its atomic writers remove their temporaries, as
    for Ctrl-C in the command itself; the worker then ends (see :func:`call_job`).
    """


#: In a worker: a stop signal came; a job is running.
_STOP = {"asked": False, "in_job": False}


def _on_stop_signal(signum: int, frame: object) -> None:
    """A worker's SIGTERM / SIGINT: interrupt the running job once, or end when idle
    (SystemExit ends a worker process as its own end does: its clean-up runs)."""
    first = not _STOP["asked"]
    _STOP["asked"] = True
    # an object whose construction the exception cut short may complain when collected
    # ("Exception ignored in ..."): the process is ending, so that is not printed
    sys.unraisablehook = _ignore_unraisable
    if not _STOP["in_job"]:
        raise SystemExit(128 + signum)  # idle: nothing half-written; the process ends
    if first:  # a second one while the job unwinds lets it finish removing its files
        raise JobTerminated()


def _ignore_unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook`` of a worker that is ending."""


def _catch_stop_signals() -> bool:
    """Install :func:`_on_stop_signal` in a worker process's main thread (True if so).

    Not in the command's own process (it has its handlers), nor in a thread (Dask runs
    jobs in threads, and only a main thread takes signals).
    """
    if multiprocessing.parent_process() is None:
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    for sig in (signal.SIGTERM, signal.SIGINT):
        if signal.getsignal(sig) not in (_on_stop_signal, signal.SIG_IGN):  # ignored: kept
            signal.signal(sig, _on_stop_signal)
    return True


def call_job(fn: Callable[[Any], dict[str, Any]], item: Any, valve: str) -> JobOutcome:
    """Run ``fn(item)`` in a worker: one thread per pool, errors turned into a failed outcome.

    In a worker process, SIGTERM or SIGINT (the command's, passed on by it, or one sent
    to the whole process group) interrupts the running job where it is: its writers
    remove their temporaries, so the valve's outputs are whole or absent; the job ends
    as failed ("terminated"), and the worker process ends as soon as it is idle.
    """
    limit_threads()
    t0, c0 = time.perf_counter(), time.process_time()
    caught = _catch_stop_signals()
    try:
        if _STOP["asked"]:
            raise JobTerminated()
        _STOP["in_job"] = caught
        try:
            result = fn(item)
        finally:
            _STOP["in_job"] = False
    except JobTerminated:
        if not caught:
            raise
        # the temporaries are gone; the process ends once idle, its own clean-up run
        signal.signal(signal.SIGALRM, _on_stop_signal)
        signal.setitimer(signal.ITIMER_REAL, 0.05)
        return JobOutcome(
            valve, "failed", "terminated", {}, time.perf_counter() - t0, time.process_time() - c0
        )
    except Exception as exc:  # a failing valve never stops the others
        logger.debug("valve %s failed", valve, exc_info=True)
        return JobOutcome(
            valve, "failed", _reason(exc), {}, time.perf_counter() - t0, time.process_time() - c0
        )
    state = "skipped" if result.pop("_skipped", False) else "done"
    return JobOutcome(
        valve, state, None, result, time.perf_counter() - t0, time.process_time() - c0
    )


class _Tally:
    def __init__(self, total: int, progress: Callable[[FleetProgress], None] | None) -> None:
        self.total, self.progress = total, progress
        self.t0 = time.perf_counter()
        self.done = self.failed = self.skipped = self.samples = self.run = 0

    def add(self, out: JobOutcome) -> None:
        self.done += 1
        self.failed += out.state == "failed"
        self.skipped += out.state == "skipped"
        if out.state != "skipped":
            self.run += 1
            self.samples += int(out.result.get("samples", 0) or 0)
        if self.progress is None:
            return
        el = time.perf_counter() - self.t0
        left = self.total - self.done
        eta = el / self.done * left if self.done else None
        self.progress(
            FleetProgress(
                self.done,
                self.total,
                self.failed,
                self.skipped,
                self.samples,
                el,
                self.samples / el if el > 0 else 0.0,
                eta,
                out,
            )
        )


def run_jobs(
    fn: Callable[[Any], dict[str, Any]],
    items: Sequence[Any],
    names: Sequence[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[FleetProgress], None] | None = None,
    connect_timeout_s: float = 30.0,
) -> list[JobOutcome]:
    """Run ``fn`` on every item, in parallel; outcomes in the order of ``items``.

    Parameters
    ----------
    fn : callable
        A module-level function (it is sent to other processes) taking one item and
        returning a dict of small, JSON-able results (``samples`` counts toward the
        rate; ``_skipped=True`` marks a job that found its outputs current).
    items : sequence
        Picklable job descriptions.
    names : sequence of str
        The valve of each item, for the outcomes and the progress.
    workers : int, optional
        Local worker processes (default: the cores). Ignored with a scheduler.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``); the jobs then
        run on its workers.
    progress : callable, optional
        Called with a :class:`FleetProgress` after each valve.
    connect_timeout_s : float
        How long to wait for the scheduler, s.

    Raises
    ------
    ParameterError
        ``workers`` below 1, a scheduler without Dask installed, or a scheduler that
        cannot be reached.
    """
    if len(items) != len(names):
        raise ParameterError(
            parameter="names", expected=f"{len(items)} names, one per item", given=names,
            owner="run_jobs", shown=f"{len(names)} names",
        )  # fmt: skip
    tally = _Tally(len(items), progress)
    if not items:
        return []
    if scheduler:
        outs = _run_dask(fn, items, names, scheduler, tally, connect_timeout_s)
    else:
        n = default_workers() if workers is None else int(workers)
        require(n >= 1, "workers", "an integer >= 1", workers, owner="run_jobs")
        outs = _run_local(fn, items, names, min(n, len(items)), tally)
    return [outs[i] for i in range(len(items))]


def _run_local(
    fn: Callable[[Any], dict[str, Any]],
    items: Sequence[Any],
    names: Sequence[str],
    workers: int,
    tally: _Tally,
) -> dict[int, JobOutcome]:
    outs: dict[int, JobOutcome] = {}
    ctx = pool_context("valvewatch.fleet._jobs")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        # at most two jobs per worker in flight: the queue never holds the whole fleet
        pending: dict[Future[JobOutcome], int] = {}
        it = iter(range(len(items)))

        def feed() -> None:
            for i in it:
                try:
                    pending[pool.submit(call_job, fn, items[i], names[i])] = i
                except BrokenProcessPool:
                    outs[i] = JobOutcome(names[i], "failed", _DIED)
                    tally.add(outs[i])
                    continue
                if len(pending) >= 2 * workers:
                    return

        try:
            feed()
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    i = pending.pop(fut)
                    try:
                        out = fut.result()
                    except BrokenProcessPool:
                        out = JobOutcome(names[i], "failed", _DIED)
                    outs[i] = out
                    tally.add(out)
                feed()
        except BaseException as exc:
            for fut in pending:
                fut.cancel()
            if isinstance(exc, KeyboardInterrupt):
                _stop_workers(pool)  # their jobs end now, their temporaries removed
            raise
    return outs


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Send SIGTERM to the pool's worker processes (see :func:`call_job`)."""
    procs = getattr(pool, "_processes", None) or {}
    for proc in list(procs.values()):
        try:
            proc.terminate()
        except (OSError, ValueError):  # pragma: no cover - it ended meanwhile
            pass


def _run_dask(
    fn: Callable[[Any], dict[str, Any]],
    items: Sequence[Any],
    names: Sequence[str],
    address: str,
    tally: _Tally,
    timeout_s: float,
) -> dict[int, JobOutcome]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ParameterError(
            f"--scheduler {address}: running on a Dask cluster needs Dask; {INSTALL_HINT}"
        ) from None
    try:
        client = Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ParameterError(
            f"--scheduler {address}: cannot reach the Dask scheduler ({_reason(exc)})"
        ) from None
    outs: dict[int, JobOutcome] = {}
    try:
        futures = {
            client.submit(
                call_job,
                fn,
                items[i],
                names[i],
                pure=False,
                key=f"valve-{i}-{names[i]}-{os.getpid()}-{time.monotonic_ns()}",
            ): i
            for i in range(len(items))
        }
        for fut in as_completed(list(futures), loop=client.loop):
            i = futures[fut]
            try:
                out = fut.result()
            except Exception as exc:  # the worker died or the task was lost
                out = JobOutcome(names[i], "failed", f"on the cluster: {_reason(exc)}")
            outs[i] = out
            tally.add(out)
            fut.release()
    finally:
        client.close()
    return outs


def run_pending(
    fn: Callable[[Any], dict[str, Any]],
    items: Sequence[Any],
    names: Sequence[str],
    kept: Callable[[Any], dict[str, Any] | None],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[FleetProgress], None] | None = None,
    noun: str | None = None,
) -> list[JobOutcome]:
    """:func:`run_jobs` on the items whose result is not kept already: one outcome per
    item, in order, ``skipped`` (with the kept result) where ``kept(item)`` gives one.

    The progress counts the skipped items as done and skipped from the start; with
    ``noun`` (``"valves"``) and a progress callback, how many are skipped is logged.
    """
    outcomes: dict[int, JobOutcome] = {}
    todo: list[int] = []
    for i, item in enumerate(items):
        result = kept(item)
        if result is not None:
            outcomes[i] = JobOutcome(names[i], "skipped", None, result)
        else:
            todo.append(i)
    total, before = len(items), len(outcomes)
    if progress is not None and noun is not None and before:
        logger.info("%d of %d %s are current and skipped", before, total, noun)

    def relay(p: FleetProgress) -> None:
        if progress is not None:
            progress(replace(p, done=p.done + before, total=total, skipped=p.skipped + before))

    ran = run_jobs(
        fn,
        [items[i] for i in todo],
        [names[i] for i in todo],
        workers=workers,
        scheduler=scheduler,
        progress=relay,
    )
    outcomes.update(zip(todo, ran, strict=True))
    return [outcomes[i] for i in range(total)]
