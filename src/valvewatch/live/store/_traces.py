"""The store's position traces: each window's samples, beside the window verdicts.

``STORE/traces/valve=V001/date=2026-12-15/part-000000000001-000000000040.parquet`` holds
one row per window (the same numbers and day parts as ``windows/``): its number, start
and end time, the sample time ``dt``, and three list columns of float32 samples at the
model's ``dt`` in engineering units: the measured ``input``, the measured ``position``
and the model's ``predicted`` position (the residual is their difference). A window's
row holds exactly its samples (the monitor's windows do not overlap); samples of a
segment's tail that completed no window are not kept.

One row per window, not per sample: a part of a day at 1 s holds ~540 rows of 160
samples instead of 86 400 rows, the window number ties a row to its verdict, and a part
is written, recovered (a number above the committed one is deleted) and compacted by the
same rules as the windows' (:func:`write_trace_parts` is the one writer). A separate
dataset, not list columns in the windows: readers of verdicts (the fleet page, ``history``)
never read trace bytes, and traces can be pruned apart from the verdicts.

A store written before traces existed has no ``traces/`` folder: :func:`read_trace` gives
no samples.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
from numpy.typing import NDArray

from ._arrow import column, list_column
from ._parts import Part
from ._windows import _TS, _times_us, listed_parts, write_day_parts

__all__ = ["TRACES", "TRACE_SCHEMA", "Trace", "TraceRecord", "read_trace", "write_trace_parts"]

#: The folder of the trace parts in a store directory.
TRACES = "traces"

_F32 = pa.list_(pa.float32())
TRACE_SCHEMA = pa.schema(
    [
        ("seq", pa.int64()),
        ("start_time", _TS),
        ("end_time", _TS),
        ("dt", pa.float64()),
        ("input", _F32),
        ("position", _F32),
        ("predicted", _F32),
    ]
)


@dataclass(frozen=True, eq=False)
class TraceRecord:
    """One window's samples as stored (engineering units, float32).

    ``input``, ``position`` and ``predicted`` have one value per sample, the first at
    ``start_time``, then every ``dt`` s; ``end_time`` is the window's (the time after
    its last sample).
    """

    seq: int
    start_time: float
    end_time: float
    dt: float
    input: NDArray[np.float32]
    position: NDArray[np.float32]
    predicted: NDArray[np.float32]


@dataclass(frozen=True, eq=False)
class Trace:
    """Samples read from the store: time (Unix s) and the three signals, by time."""

    t: NDArray[np.float64]
    input: NDArray[np.float32]
    position: NDArray[np.float32]
    predicted: NDArray[np.float32]

    @property
    def residual(self) -> NDArray[np.float32]:
        """Measured minus predicted position."""
        return self.position - self.predicted

    @property
    def size(self) -> int:
        return int(self.t.size)


def _table(recs: Sequence[Any]) -> pa.Table:
    return pa.table(
        {
            "seq": column([r.seq for r in recs], pa.int64()),
            "start_time": _times_us([r.start_time for r in recs]),
            "end_time": _times_us([r.end_time for r in recs]),
            "dt": column([r.dt for r in recs], pa.float64()),
            "input": list_column([r.input for r in recs], pa.float32()),
            "position": list_column([r.position for r in recs], pa.float32()),
            "predicted": list_column([r.predicted for r in recs], pa.float32()),
        },
        schema=TRACE_SCHEMA,
    )


def write_trace_parts(
    root: Path, valve: str, traces: Sequence[TraceRecord], sid: str | None = None
) -> list[Path]:
    """Write ``traces`` of ``valve`` under ``root`` (the traces folder), a part per day."""
    return write_day_parts(root, valve, traces, _table, sid)


def _empty() -> Trace:
    z = np.zeros(0, dtype=np.float32)
    return Trace(np.zeros(0), z, z.copy(), z.copy())


def read_trace(
    root: Path,
    valve: str,
    committed_seq: int,
    since: float | None = None,
    until: float | None = None,
    parts: Callable[[str], list[Part]] | None = None,
) -> Trace:
    """The committed samples of ``valve`` whose time is in ``[since, until)``, by time.

    Only the parts ``parts(valve)`` lists (those the store recorded; default: those on
    disk); parts whose first window number is above ``committed_seq`` are ignored,
    repeated window numbers read once (as the windows' reader does).
    """
    day = lambda t: _dt.datetime.fromtimestamp(t, tz=_dt.UTC).date().isoformat()  # noqa: E731
    lo_day = None if since is None else day(since)
    hi_day = None if until is None else day(until + 86400.0)  # a window may end the next day
    tables = []
    for p, first, _last in listed_parts(root, valve, parts, committed_seq):
        d = p.parent.name[5:]
        if first > committed_seq or (lo_day and d < lo_day) or (hi_day and d > hi_day):
            continue
        # every trace part is written with TRACE_SCHEMA: the plain reader (no dataset layer)
        tables.append(pq.ParquetFile(p).read().select(TRACE_SCHEMA.names).cast(TRACE_SCHEMA))
    if not tables:
        return _empty()
    tab = pa.concat_tables(tables)
    seq = tab["seq"].to_numpy()
    start = tab["start_time"].cast(pa.int64()).to_numpy() / 1e6
    end = tab["end_time"].cast(pa.int64()).to_numpy() / 1e6
    keep = seq <= committed_seq
    if since is not None:
        keep &= end > since
    if until is not None:
        keep &= start < until
    idx = np.flatnonzero(keep)
    _, first_of = np.unique(seq[idx], return_index=True)  # sorted by number, each once
    idx = idx[first_of]
    if idx.size == 0:
        return _empty()
    tab = tab.take(pa.array(idx))
    n = pc.list_value_length(tab["position"]).to_numpy(zero_copy_only=False).astype(np.int64)
    dt = tab["dt"].to_numpy()
    t0 = tab["start_time"].cast(pa.int64()).to_numpy() / 1e6
    k = np.arange(int(n.sum())) - np.repeat(np.r_[0, np.cumsum(n)[:-1]], n)
    t = np.repeat(t0, n) + k * np.repeat(dt, n)
    cols = {
        c: pc.list_flatten(tab[c]).to_numpy().astype(np.float32, copy=False)
        for c in ("input", "position", "predicted")
    }
    sel = np.ones(t.size, dtype=bool)
    if since is not None:
        sel &= t >= since
    if until is not None:
        sel &= t < until
    return Trace(t[sel], cols["input"][sel], cols["position"][sel], cols["predicted"][sel])
