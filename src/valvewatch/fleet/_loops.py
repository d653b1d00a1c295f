"""``fleet loop-check``: every loop of a loop manifest checked on the fleet's executor.

Each loop's job reads its record as ``valvewatch loop-check`` does
(:meth:`LoopRow.record`), judges it with :func:`valvewatch.loops.check_loop`, writes
the signal its oscillation was judged on (``RESULTS/loop-signals/LOOP.npy``, only for
a loop that oscillates), its trace for the dashboard
(``RESULTS/loop-traces/LOOP.parquet``, :mod:`valvewatch.fleet._loop_trace`) and then,
last, its receipt (``RESULTS/receipts/loops/LOOP.json``:
the size and modification time of its file, a hash of its manifest cells, the size of
its outputs and its result). A re-run skips a loop whose receipt matches as the valve
jobs do (:mod:`valvewatch.fleet._jobs`). When every job has ended, the oscillating
loops' signals are compared as :func:`valvewatch.loops.check_loops` compares them
(:func:`valvewatch.loops.shared_oscillations`), and ``RESULTS/loops.parquet`` is
written atomically, one row per loop of the manifest (:data:`LOOP_RESULT_COLUMNS`).
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._atomic import atomic_path
from .._errors import DataError
from ._executor import FleetProgress, JobOutcome, run_pending
from ._jobs import FleetRun
from ._layout import (
    LOOP_SIGNALS_DIR,
    LOOP_TRACES_DIR,
    loop_receipt_path,
    loop_signal_path,
    loop_trace_path,
    loops_path,
)
from ._loop_manifest import LoopManifest, LoopRow
from ._loop_trace import write_loop_trace
from ._receipts import file_stat, kept_result, write_receipt

__all__ = ["LOOP_RESULT_COLUMNS", "fleet_loop_check", "loop_frame", "loop_result"]

logger = logging.getLogger(__name__)

KIND = "loop-check"

#: Columns of ``loops.parquet``, in order.
LOOP_RESULT_COLUMNS = (
    "loop",
    "state",
    "reason",
    "file",
    "tag",
    "samples",
    "dt_s",
    "loop_type",
    "loop_type_source",
    "op_in_span",
    "judged_start",
    "judged_stop",
    "oscillation",
    "period_s",
    "regularity",
    "oscillation_periods",
    "oscillation_amplitude",
    "oscillation_signal",
    "oscillation_source",
    "shared_with",
    "stiction",
    "probability",
    "size_pct",
    "slip_jump_pct",
    "size_low_pct",
    "size_high_pct",
    "stiction_reason",
    "methods",
    "travel_pct",
    "reversals",
    "time_at_limits_s",
    "time_in_manual_s",
    "travel_signal",
)

_FLOATS = ("dt_s", "period_s", "regularity", "oscillation_amplitude", "probability", "size_pct",
           "slip_jump_pct", "size_low_pct", "size_high_pct", "travel_pct", "time_at_limits_s",
           "time_in_manual_s")  # fmt: skip
_INTS = ("samples", "judged_start", "judged_stop", "oscillation_periods", "reversals")
_BOOLS = ("op_in_span", "oscillation")


def loop_result(check: Any) -> dict[str, Any]:
    """One loop's row of ``loops.parquet`` (without ``loop``, ``state``, ``reason``) from
    a :class:`~valvewatch.loops.LoopCheck`: its :meth:`~valvewatch.loops.LoopCheck.to_dict`
    made flat, each method's evidence as one JSON string (``methods``)."""
    d = check.to_dict()
    osc, st, valve = d["oscillation"], d["stiction"], d["valve"]
    seg = d["judged_samples"] or (None, None)
    lo, hi = st["interval_pct"] or (None, None)
    return {
        "file": d["source"], "tag": d["tag"], "samples": d["samples"], "dt_s": d["dt_s"],
        "loop_type": d["loop_type"], "loop_type_source": d["loop_type_source"],
        "op_in_span": d["op_in_span"], "judged_start": seg[0], "judged_stop": seg[1],
        "oscillation": osc["present"], "period_s": osc["period_s"],
        "regularity": osc["regularity"], "oscillation_periods": check.oscillation.periods,
        "oscillation_amplitude": check.oscillation.amplitude,
        "oscillation_signal": osc["signal"],
        "stiction": st["verdict"], "probability": st["probability"],
        "size_pct": st["size_pct"], "slip_jump_pct": st["slip_jump_pct"],
        "size_low_pct": lo, "size_high_pct": hi, "stiction_reason": st["reason"],
        "methods": json.dumps(st["methods"], allow_nan=False),
        "travel_pct": valve["travel_pct"], "reversals": valve["reversals"],
        "time_at_limits_s": valve["time_at_limits_s"],
        "time_in_manual_s": valve["time_in_manual_s"], "travel_signal": valve["signal"],
    }  # fmt: skip


@dataclass(frozen=True)
class _LoopJob:
    row: LoopRow
    out: str
    options: str
    manifest: str


def _inputs(job: _LoopJob) -> list[dict[str, Any]]:
    return [file_stat(job.row.file, os.path.dirname(job.manifest))]


def _current(job: _LoopJob) -> dict[str, Any] | None:
    """The result kept by the loop's receipt when its outputs are complete and current."""
    try:
        inputs = _inputs(job)
    except OSError:  # the loop's file gone: not current (its job says why)
        return None
    if not loop_trace_path(job.out, job.row.loop).is_file():
        return None  # results written before traces were kept: run it again for its trace
    path = loop_receipt_path(job.out, job.row.loop)
    return kept_result(path, kind=KIND, options=job.options, inputs=inputs, out=job.out)


def _write_receipt(job: _LoopJob, inputs: list[dict[str, Any]], result: dict[str, Any]) -> None:
    sig = loop_signal_path(job.out, job.row.loop)
    trace = loop_trace_path(job.out, job.row.loop)
    write_receipt(
        loop_receipt_path(job.out, job.row.loop),
        kind=KIND,
        name=("loop", job.row.loop),
        options=job.options,
        inputs=inputs,
        outputs=[p for p in (sig, trace) if p.is_file()],
        out=job.out,
        result=result,
    )


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not np.isfinite(value):  # not JSON
        return None
    return value


def run_loop_job(job: _LoopJob) -> dict[str, Any]:
    """One loop's job in a worker: its signal (when it oscillates) and its trace, then
    its receipt."""
    from ..loops import check_loop

    loop_receipt_path(job.out, job.row.loop).unlink(missing_ok=True)
    sig = loop_signal_path(job.out, job.row.loop)
    sig.unlink(missing_ok=True)  # no stale signal or trace if it fails
    loop_trace_path(job.out, job.row.loop).unlink(missing_ok=True)
    inputs = _inputs(job)  # before reading: a file changed meanwhile runs again next time
    check = check_loop(job.row.record())
    result = {k: _finite(v) for k, v in loop_result(check).items()}
    if check.oscillation.present:
        sig.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(sig) as tmp, open(tmp, "wb") as fh:
            np.save(fh, np.asarray(check.judged_signal, dtype=np.float64), allow_pickle=False)
    write_loop_trace(job.out, job.row.loop, check.record)
    _write_receipt(job, inputs, result)
    return result


def check_loop_results_folder(out: str | os.PathLike[str]) -> None:
    """A :class:`DataError` when ``out`` is a file, or holds a ``loops.parquet`` or a
    ``loop-signals`` or ``loop-traces`` folder that ``fleet loop-check`` did not write
    (no loop receipts beside them): they are never replaced."""
    p = Path(out)
    if not p.exists():
        return
    if not p.is_dir():
        raise DataError(f"{p}: exists and is not a folder; give another --out")
    if loop_receipt_path(p, "x").parent.is_dir():
        return  # a results folder of an earlier fleet loop-check
    for q in (loops_path(p), p / LOOP_SIGNALS_DIR, p / LOOP_TRACES_DIR):
        if q.exists():
            raise DataError(
                f"{q}: exists and was not written by fleet loop-check; it is left as it is: "
                "move it away or give another --out"
            )


def _shared(out: str, outcomes: list[JobOutcome]) -> list[JobOutcome]:
    """The outcomes with ``oscillation_source`` and ``shared_with`` (loop names, comma
    separated) of every checked loop: the oscillating loops' signals compared as
    :func:`valvewatch.loops.check_loops` compares them."""
    from ..loops import Oscillation, shared_oscillations

    ok = [i for i, o in enumerate(outcomes) if o.state != "failed"]
    osc = [i for i in ok if outcomes[i].result.get("oscillation")]
    signals = []
    for i in osc:
        r = outcomes[i].result
        x = np.load(loop_signal_path(out, outcomes[i].valve), allow_pickle=False)
        o = Oscillation(
            True, r["period_s"], r["regularity"], int(r["oscillation_periods"]),
            float(r["oscillation_amplitude"]), str(r["oscillation_signal"]),
        )  # fmt: skip
        signals.append((x, float(r["dt_s"]), o))
    shared = shared_oscillations(signals)
    alone = len(ok) < 2
    found = {i: [outcomes[osc[j]].valve for j, _ in s] for i, s in zip(osc, shared, strict=True)}
    new = list(outcomes)
    for i in ok:
        names = found.get(i)
        source = "unknown" if names is None or alone else ("shared" if names else "own")
        extra = {"oscillation_source": source, "shared_with": ",".join(names or [])}
        new[i] = replace(outcomes[i], result={**outcomes[i].result, **extra})
    return new


def fleet_loop_check(
    manifest: LoopManifest,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[FleetProgress], None] | None = None,
    force: bool = False,
) -> FleetRun:
    """Check every loop of ``manifest``; write ``out/loops.parquet``, one row per loop.

    Parameters
    ----------
    manifest : LoopManifest
        From :func:`read_loop_manifest`.
    out : path-like
        Results folder (made if missing).
    workers : int, optional
        Local worker processes (default: the cores).
    scheduler : str, optional
        Dask scheduler address; the loops then run on its cluster.
    progress : callable, optional
        Called with a :class:`FleetProgress` after each loop.
    force : bool
        Check every loop, even those whose results are current.

    Returns
    -------
    FleetRun
        One outcome per loop (``kind`` ``"loop-check"``); each result is its row of
        ``loops.parquet`` (:func:`loop_frame`). A loop whose file cannot be read fails
        alone, with its reason.

    Raises
    ------
    DataError
        ``out`` holds a ``loops.parquet`` or ``loop-signals`` that no fleet loop-check
        wrote: nothing of it is replaced.
    """
    t0 = time.perf_counter()
    check_loop_results_folder(out)
    out_s = os.path.abspath(out)
    Path(out_s).mkdir(parents=True, exist_ok=True)
    mpath = os.path.abspath(manifest.path)
    jobs = [_LoopJob(r, out_s, r.options_hash(KIND), mpath) for r in manifest.loops]
    outcomes = run_pending(
        run_loop_job,
        jobs,
        [job.row.loop for job in jobs],
        (lambda job: None) if force else _current,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
    )
    final = _shared(out_s, outcomes)
    run = FleetRun(KIND, final, time.perf_counter() - t0)
    with atomic_path(loops_path(out_s)) as tmp:
        loop_frame(run).to_parquet(tmp, index=False)
    return run


def loop_frame(run: FleetRun) -> pd.DataFrame:
    """One row per loop (:data:`LOOP_RESULT_COLUMNS`) from a loop-check run."""
    rows = []
    for o in run.outcomes:
        row = {c: o.result.get(c) for c in LOOP_RESULT_COLUMNS}
        row.update(loop=o.valve, state="done" if o.state == "skipped" else o.state,
                   reason=o.reason)  # fmt: skip
        rows.append(row)
    frame = pd.DataFrame(rows, columns=list(LOOP_RESULT_COLUMNS))
    for c in _FLOATS:
        frame[c] = frame[c].astype("float64")
    for c in _INTS:
        frame[c] = frame[c].astype("Int64")
    for c in _BOOLS:
        frame[c] = frame[c].astype("boolean")
    strings = set(LOOP_RESULT_COLUMNS) - set(_FLOATS) - set(_INTS) - set(_BOOLS)
    for c in strings:
        frame[c] = frame[c].astype("string")
    return frame
