"""The loops of a fleet results directory (``valvewatch fleet loop-check``), as the
dashboard shows them.

:class:`LoopResults` reads ``RESULTS/loops.parquet`` (one row per loop: the verdict, its
probability, S and J with the interval of S, each method's evidence, the oscillation,
the valve's health) and each loop's trace (``RESULTS/loop-traces/LOOP.parquet``,
:func:`valvewatch.fleet.read_loop_trace`), through the fleet's own layout and readers.
The list is in the order of the plant report (:func:`valvewatch.fleet.loop_order`: the
most probably sticking first, then by name), then the loops whose check failed. A
loop's trend (OP, PV and SP over time) is min/max-decimated to the chart's width
(:func:`~._decimate.minmax_decimate`); its OP-PV plot is the path of the judged stretch
through a grid of cells (:func:`~._health.signature_cells`), with a level loop's PV
replaced by its rate of change, as the sticking-valve fit judges it (docs/loops.md).
"""

from __future__ import annotations

import json
import math
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from .._errors import DataError, ParameterError, check_param
from ..fleet import LOOP_RESULT_COLUMNS, loop_order, loops_path, read_loop_trace
from ..live import check_valve_name
from ._data import MAX_POINTS
from ._decimate import minmax_decimate
from ._facts import decimated_series
from ._source import NotFound

__all__ = ["OP_PV_CELLS", "TREND_SERIES", "LoopResults", "ResultsLoops", "loop_trace_body"]

#: The trend's series (columns of a loop's trace).
TREND_SERIES = ("op", "pv", "sp")
#: Cells per side of the OP-PV plot's grid.
OP_PV_CELLS = 120


def _value(x: Any) -> Any:
    """A cell of ``loops.parquet`` as JSON: None for a missing value, plain numbers."""
    if x is None or x is pd.NA:
        return None
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def file_stamp(p: Path) -> tuple[int, int, int] | None:
    """A file's modification time, size and inode (None: it is not there): when it
    changes, the file was replaced, and what was read from it is read again."""
    try:
        s = p.stat()
    except OSError:
        return None
    return (s.st_mtime_ns, s.st_size, s.st_ino)


def _row(r: Mapping[Any, Any]) -> dict[str, Any]:
    """One loop's row as the pages and ``/api/loops`` give it: the parquet's columns,
    with ``methods`` parsed (a list of each method's evidence)."""
    out = {str(k): _value(v) for k, v in r.items()}
    try:
        methods = json.loads(out["methods"]) if out.get("methods") else []
    except ValueError:
        methods = []
    out["methods"] = methods if isinstance(methods, list) else []
    return out


def _read_loops(p: Path) -> pd.DataFrame:
    """``loops.parquet``, checked: a :class:`DataError` naming the file if it cannot be
    read, lacks a column of :data:`~valvewatch.fleet.LOOP_RESULT_COLUMNS`, or names a
    loop badly or twice."""
    try:
        frame = pd.read_parquet(p)
    except (OSError, ValueError) as exc:
        raise DataError(f"{p}: not a readable loop table ({' '.join(str(exc).split())})") from None
    missing = [c for c in LOOP_RESULT_COLUMNS if c not in frame.columns]
    if missing:
        raise DataError(f"{p}: not a loop table of fleet loop-check: no column {missing[0]!r}")
    for name in frame["loop"]:
        try:
            check_valve_name(name)
        except ParameterError:
            raise DataError(f"{p}: column 'loop' has a bad loop name {str(name)[:40]!r}") from None
    if frame["loop"].duplicated().any():
        dup = frame.loc[frame["loop"].duplicated(), "loop"].iloc[0]
        raise DataError(f"{p}: column 'loop' lists {dup!r} twice")
    return frame


class LoopResults:
    """Reads a results directory's loops; safe to share between threads.

    Parameters
    ----------
    path : str or path-like
        The results directory (it may hold no loops: then :meth:`rows` is empty).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._rows: tuple[object, list[dict[str, Any]]] | None = None

    def version(self) -> object:
        """Changes whenever ``loops.parquet`` is replaced (a new ``fleet loop-check``)."""
        return file_stamp(loops_path(self.path))

    def rows(self) -> list[dict[str, Any]]:
        """Every loop, the most probably sticking first; the failed ones last."""
        p = loops_path(self.path)
        stamp = file_stamp(p)
        with self._lock:
            if self._rows is not None and self._rows[0] == stamp:
                return self._rows[1]
        rows: list[dict[str, Any]] = []
        if stamp is not None:
            frame = _read_loops(p)
            done = loop_order(frame)
            failed = frame[frame["state"] != "done"].sort_values("loop")
            rows = [_row(r) for r in pd.concat([done, failed]).to_dict("records")]
        with self._lock:
            self._rows = (stamp, rows)
        return rows

    def row(self, name: str) -> dict[str, Any]:
        """Loop ``name``'s row (:class:`NotFound` if the results have no such loop)."""
        check_valve_name(name)
        for r in self.rows():
            if r["loop"] == name:
                return r
        raise NotFound(f"the fleet results have no loop {name!r}")

    def trace(self, name: str, points: int) -> dict[str, Any]:
        """``/api/loops/{name}/trace``: the loop's trend and OP-PV plot."""
        check_param("trace", "points", 1 <= points <= MAX_POINTS, f"1..{MAX_POINTS}", points)
        row = self.row(name)
        return loop_trace_body(row, read_loop_trace(self.path, name), points)


def loop_trace_body(row: dict[str, Any], trace: Any, points: int) -> dict[str, Any]:
    """A loop's trend, min/max-decimated to ``points`` columns, and its OP-PV plot.

    ``trace`` is :func:`valvewatch.fleet.read_loop_trace`'s (None: no trace kept).
    Returns ``loop``, ``stored``, ``note``, ``unix`` (whether ``t`` is Unix s, else s
    from the record's first sample), ``pv_unit``, ``samples`` (kept in the trace),
    ``points``, ``decimated``, ``since_unix``, ``until_unix``, ``t``, ``count``, ``op``,
    ``pv``, ``sp`` (``min``, ``max``, ``mean`` per column), ``judged`` (the judged
    stretch's first and last time, or None) and ``op_pv`` (the cells of the judged
    stretch's path, as :func:`~._health.signature_cells`, with ``y_signal``: ``pv``, or
    ``pv_rate`` for a level loop, per s).
    """
    from ._health import signature_cells

    name = row["loop"]
    out: dict[str, Any] = {"loop": name, "stored": trace is not None, "note": None}
    if trace is None:
        note = (
            "no trace stored: the loop's check failed"
            if row.get("state") != "done"
            else "no trace stored (results written before traces were kept): run "
            "'valvewatch fleet loop-check' again to keep one"
        )
        out |= {"note": note, "unix": False, "pv_unit": "", "samples": 0, "op_pv": None}
        t = np.zeros(0)
        cols: dict[str, ArrayLike] = {k: np.zeros(0) for k in TREND_SERIES}
    else:
        f = trace.frame
        t = f["time_s"].to_numpy(dtype=np.float64)
        cols = {k: f[k].to_numpy(dtype=np.float64) for k in TREND_SERIES}
        out |= {"unix": trace.unix, "pv_unit": trace.pv_unit, "samples": len(f)}
    since = float(t[0]) if t.size else 0.0
    until = float(t[-1]) + 1e-3 if t.size else 1.0
    d = minmax_decimate(t, cols, since, until, points)
    out |= {
        "points": int(d.t.size),
        "decimated": bool(d.t.size < d.count.sum()),
        "since_unix": since,
        "until_unix": until,
        "t": d.t.tolist(),
        "count": d.count.tolist(),
    }
    out |= decimated_series(d, TREND_SERIES)
    out["judged"] = None
    if trace is not None:
        f = trace.frame
        start, stop = row.get("judged_start"), row.get("judged_stop")
        judged = f
        if start is not None and stop is not None:
            judged = f[(f["sample"] >= start) & (f["sample"] < stop)]
        if len(judged):
            out["judged"] = [float(judged["time_s"].iloc[0]), float(judged["time_s"].iloc[-1])]
        level = row.get("loop_type") == "level"
        y = "pv_rate" if level else "pv"
        cells = signature_cells(
            judged["op"].to_numpy(float),
            judged[y].to_numpy(float),
            cells=OP_PV_CELLS,
            t=judged["time_s"].to_numpy(float),
        )
        out["op_pv"] = {**cells, "y_signal": y}
    return out


class ResultsLoops:
    """The loop questions of :class:`~._source.DataSource`, answered from a results
    directory's :class:`LoopResults` (``loop_results``)."""

    loop_results: LoopResults

    def loops(self) -> list[dict[str, Any]]:
        """The loops of ``loops.parquet``, the most probably sticking first."""
        return self.loop_results.rows()

    def loop(self, name: str) -> dict[str, Any]:
        """Loop ``name``'s row of ``loops.parquet``, its methods' evidence parsed."""
        return self.loop_results.row(name)

    def loop_trace(self, name: str, points: int) -> dict[str, Any]:
        """Loop ``name``'s trend (OP, PV, SP) and OP-PV plot from its stored trace."""
        return self.loop_results.trace(name, points)
