"""Each loop's trace in a results directory: its OP, PV and SP over time, for the pages
that draw them (the dashboard's loop page: the trend and the OP-PV plot).

``fleet loop-check`` writes ``RESULTS/loop-traces/LOOP.parquet`` beside ``loops.parquet``
(:func:`write_loop_trace`), so that the results show a loop's picture after its record
has moved or gone. A record of at most :data:`MAX_TRACE_SAMPLES` samples is kept whole;
a longer one keeps, in each of ``MAX_TRACE_SAMPLES // 5`` equal stretches of samples, the
first sample and those with the stretch's least and greatest OP and PV: whole samples, so
every kept OP is paired with the PV of the same instant (the OP-PV plot needs the pairs)
and the trend keeps each stretch's extremes.

Columns (:data:`TRACE_COLUMNS`): ``sample`` (the sample's number in the record), ``time_s``
(Unix s when the record has date-times, else s from its first sample: the file's
``time`` metadata says ``unix`` or ``elapsed``), ``op``, ``pv``, ``sp`` (NaN without a
setpoint), ``auto`` (the controller in automatic) and ``pv_rate`` (the PV's change per s
from the sample before, of the whole record: what a level loop's OP-PV plot shows, as
the sticking-valve fit judges a level's rate of change; NaN at the first sample).
"""

from __future__ import annotations

import datetime as _dt
import itertools
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from numpy.typing import NDArray

from .._atomic import atomic_path
from .._errors import DataError
from ._layout import loop_trace_path

__all__ = [
    "MAX_TRACE_SAMPLES",
    "TRACE_COLUMNS",
    "LoopTrace",
    "kept_samples",
    "read_loop_trace",
    "write_loop_trace",
]

#: The most samples a loop's trace keeps.
MAX_TRACE_SAMPLES = 4000
#: Columns of a loop's trace file, in order.
TRACE_COLUMNS = ("sample", "time_s", "op", "pv", "sp", "auto", "pv_rate")


def kept_samples(op: NDArray[np.float64], pv: NDArray[np.float64], limit: int) -> NDArray[np.int64]:
    """The samples a trace of at most ``limit`` rows keeps, in order.

    >>> kept_samples(np.arange(6.0), np.zeros(6), 10).tolist()
    [0, 1, 2, 3, 4, 5]
    >>> x = np.array([0.0, 5, 1, 1, 1, -3, 1, 1, 1, 1])
    >>> kept_samples(x, x, 5).tolist()  # one stretch: its first sample, least and greatest
    [0, 1, 5]
    """
    n = op.size
    if n <= limit:
        return np.arange(n, dtype=np.int64)
    edges = np.linspace(0, n, max(1, limit // 5) + 1).astype(np.int64)
    keep = [edges[:-1]]
    for a in (op, pv):
        finite = np.isfinite(a)
        lo, hi = np.where(finite, a, np.inf), np.where(finite, a, -np.inf)
        for b in (lo, -hi):
            at = [int(np.argmin(b[s:e])) for s, e in itertools.pairwise(edges)]
            keep.append(edges[:-1] + np.asarray(at, dtype=np.int64))
    return np.unique(np.concatenate(keep))


def _start_unix(time_start: str | None) -> float | None:
    if not time_start:
        return None
    try:
        t = _dt.datetime.fromisoformat(time_start)
    except ValueError:
        return None
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.UTC)
    return t.timestamp()


def trace_table(record: Any, limit: int = MAX_TRACE_SAMPLES) -> pa.Table:
    """A :class:`~valvewatch.data.LoopRecord`'s trace (:data:`TRACE_COLUMNS`)."""
    op = np.asarray(record.op, dtype=np.float64)
    pv = np.asarray(record.pv, dtype=np.float64)
    n = op.size
    rel = np.arange(n) * record.dt if record.time_s is None else np.asarray(record.time_s, float)
    start = _start_unix(record.time_start)
    t = rel + (start or 0.0)
    sp = np.full(n, np.nan) if record.sp is None else np.asarray(record.sp, dtype=np.float64)
    auto = np.ones(n, bool) if record.auto is None else np.asarray(record.auto, dtype=bool)
    rate = np.full(n, np.nan)
    if n > 1:
        step = np.diff(rel)
        rate[1:] = np.diff(pv) / np.where(step > 0, step, np.nan)
    k = kept_samples(op, pv, limit)
    cols = {"sample": k, "time_s": t[k], "op": op[k], "pv": pv[k], "sp": sp[k],
            "auto": auto[k], "pv_rate": rate[k]}  # fmt: skip
    meta = {"time": "unix" if start is not None else "elapsed", "pv_unit": record.pv_unit or ""}
    table = pa.table(cols)
    return table.replace_schema_metadata({k: v for k, v in meta.items()})


def write_loop_trace(results: str | os.PathLike[str], loop: str, record: Any) -> Path:
    """Write ``RESULTS/loop-traces/LOOP.parquet`` (atomically) from ``loop``'s record."""
    path = loop_trace_path(results, loop)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        pq.write_table(trace_table(record), tmp)
    return path


class LoopTrace:
    """A loop's trace as read back: its columns, and whether ``time_s`` is Unix s.

    Attributes
    ----------
    frame : pandas.DataFrame
        The :data:`TRACE_COLUMNS`.
    unix : bool
        Whether ``time_s`` is Unix s (else s from the record's first sample).
    pv_unit : str
        The PV's unit, when the record said it.
    """

    def __init__(self, frame: pd.DataFrame, unix: bool, pv_unit: str) -> None:
        self.frame = frame
        self.unix = unix
        self.pv_unit = pv_unit


def read_loop_trace(results: str | os.PathLike[str], loop: str) -> LoopTrace | None:
    """``loop``'s trace, or None when the results keep none (written before traces were
    kept, or the loop failed); a :class:`DataError` naming the file if it is damaged."""
    path = loop_trace_path(results, loop)
    if not path.is_file():
        return None
    try:
        table = pq.read_table(path)
        frame = table.select(list(TRACE_COLUMNS)).to_pandas()
    except (OSError, ValueError, KeyError, pa.ArrowException) as exc:
        raise DataError(f"{path}: not a readable loop trace ({exc})") from None
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    return LoopTrace(frame, meta.get("time") == "unix", meta.get("pv_unit", ""))
