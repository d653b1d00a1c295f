"""What the dashboard shows of a fleet results directory (``valvewatch fleet detect --out``).

The layout read here is the fleet's own (:func:`valvewatch.fleet.summary_path`,
:func:`~valvewatch.fleet.windows_path`, :func:`~valvewatch.fleet.receipt_path`; see
docs/fleet.md): the summary, one window table per valve, and each valve's receipt
(for its ``diagnosis_note``).

:class:`FleetResultsReader` answers the same questions as :class:`StoreReader` (the
fleet, one valve, its windows, the alarms), so the application serves either without
asking which it has. A results directory is a batch result, not a live monitor: it has
no alarms and no actions; its NE 107 status is the persistence rule's
(:mod:`valvewatch.fleet`), and a valve whose processing failed has none. Files are read
again only when their size, time or inode changed (``fleet detect`` replaces them
atomically).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .._errors import DataError, check_param
from ..fleet import (
    LOOPS_FILE,
    SUMMARY_FILE,
    is_fleet_results,
    is_loop_results,
    receipt_path,
    summary_path,
    windows_path,
)
from ..live import check_valve_name, to_datetime
from ..ne107 import NE107
from ._data import EARLIEST, NO_STATUS, SERIES, StoreReader
from ._facts import status_info, window_facts, windows_body
from ._loops import LoopResults, ResultsLoops, file_stamp
from ._source import Capabilities, DataSource
from ._words import residual_limits_pct

__all__ = [
    "NO_ALARMS",
    "RESULTS_CAPABILITIES",
    "SUMMARY_FACTS",
    "FleetResultsReader",
    "open_source",
]

#: What the alarm list says over a results directory.
NO_ALARMS = (
    "A fleet results directory has no alarms: it is a batch result of 'valvewatch fleet "
    "detect', not a live monitor. Each valve's NE 107 status comes from the persistence "
    "rule over its windows; serve a monitor's store for the ISA-18.2 alarm list."
)
#: Why actions are refused over a results directory.
READ_ONLY = "a fleet results directory is read-only (a batch result): it has no alarm to act on"
_NEEDED = ("valve", "state", "windows", "status", "status_code", "threshold")
_DIAGNOSIS = ("diagnosis_fault", "diagnosis_size", "diagnosis_unit")
_WINDOW_COLS = ["end_time_s", *SERIES, "energy_residual", "faulty"]
#: The window columns a residual limit is derived from, in residual_limits_pct's order.
_LIMIT_COLS = ("energy_residual", "score", "threshold", "residual_rms_pct")
#: Window columns shown when present (older or other results may lack them).
_OPTIONAL = ("residual_rms_pct", "energy_residual")
#: Status shown for a valve whose processing failed (no NE 107 status).
NOT_SCORED = {"status": NO_STATUS, "status_code": None, "status_label": "Not scored"}
#: What a results directory can do: a batch result, read-only, without alarms or
#: samples; its valve pages offer spans of hours (a batch record is hours or days long).
RESULTS_CAPABILITIES = Capabilities(
    live=False,
    alarms=False,
    actions=False,
    trace=False,
    what="fleet results, read-only",
    has="the fleet results have",
    no_actions=READ_ONLY,
    no_alarms=NO_ALARMS,
    spans=("1h", "6h", "1d"),
    loops=True,
)
#: Summary columns shown on a valve's page over fleet results, and their headings.
SUMMARY_FACTS = (
    ("state", "processing"),
    ("reason", "why it failed"),
    ("samples", "samples"),
    ("windows", "windows"),
    ("faulty", "faulty windows"),
    ("faulty_fraction", "faulty fraction"),
    ("first_fault_time", "first faulty window (UTC)"),
    ("alarm_time", "alarm, onset the persistence rule sees (UTC)"),
    ("max_ratio", "largest score / threshold"),
    ("ratio_trend_per_day", "score trend, thresholds / day"),
    ("threshold", "threshold"),
    ("false_alarm_rate", "false-alarm rate calibrated to"),
    ("alarm_count", "faulty windows in a block that flag the valve"),
    ("block", "block, windows"),
)


def _value(x: Any) -> Any:
    """A summary cell as JSON: None for a missing value, plain Python numbers."""
    if x is None or x is pd.NA or x is pd.NaT:
        return None
    if isinstance(x, pd.Timestamp):
        return x.isoformat()
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _num(x: Any) -> float | None:
    v = _value(x)
    return None if v is None else float(v)


class FleetResultsReader(ResultsLoops):
    """Reads ``fleet detect`` results for the dashboard; safe to share between threads.

    Parameters
    ----------
    path : str or path-like
        The results directory (a :class:`DataError` if it is not one or is damaged).
    tags : mapping of str to dict, optional
        Each valve's tag metadata (``description``, ``service``, ``area``, ``unit``), as
        :func:`~._tags.read_tags` reads a manifest's optional columns.
    """

    capabilities = RESULTS_CAPABILITIES

    def __init__(
        self, path: str | Path, tags: Mapping[str, Mapping[str, str]] | None = None
    ) -> None:
        self.path = Path(path)
        self.tags = {k: dict(v) for k, v in (tags or {}).items()}
        self._lock = threading.Lock()
        self._summary: tuple[object, pd.DataFrame] | None = None
        self._windows: dict[str, tuple[object, pd.DataFrame]] = {}
        self._last: dict[str, tuple[object, dict[str, Any] | None]] = {}
        self._rows: tuple[object, list[dict[str, Any]]] | None = None
        self.loop_results = LoopResults(self.path)
        self.summary()
        self.loops()

    # --- the data source interface -----------------------------------------------------

    @contextlib.contextmanager
    def open(self) -> Iterator[FleetResultsReader]:
        """For the application's ``with reader.open() as store``: the reader itself."""
        yield self

    def close(self) -> None:
        """Nothing to close (files are read whole and closed)."""

    def version(self) -> object:
        """Changes whenever ``summary.parquet`` or ``loops.parquet`` is replaced (a new
        ``fleet detect`` or ``fleet loop-check``)."""
        return (file_stamp(summary_path(self.path)), self.loop_results.version())

    def has_valve(self, name: str) -> bool:
        """Whether the summary has a row for valve ``name`` (checked as a valve name)."""
        check_valve_name(name)
        return name in set(self.summary()["valve"])

    # --- reading -------------------------------------------------------------------------

    def summary(self) -> pd.DataFrame:
        """The summary table, checked (a :class:`DataError` naming the file if damaged)."""
        p = summary_path(self.path)
        stamp = file_stamp(p)
        with self._lock:
            if self._summary is not None and self._summary[0] == stamp:
                return self._summary[1]
        if stamp is None and is_loop_results(self.path):  # loops only: no valves
            return pd.DataFrame({c: pd.Series(dtype=object) for c in _NEEDED})
        try:
            df = pq.read_table(p).to_pandas()
        except (OSError, ValueError) as exc:
            raise DataError(f"{p}: not a readable fleet summary ({exc})") from None
        missing = [c for c in _NEEDED if c not in df.columns]
        if missing:
            raise DataError(f"{p}: not a fleet summary: no column {missing[0]!r}")
        bad = [str(v) for v in df["valve"] if not isinstance(v, str) or not _valid_name(v)]
        if bad:
            raise DataError(f"{p}: column 'valve' has a bad valve name {bad[0]!r}")
        if df["valve"].duplicated().any():
            dup = df.loc[df["valve"].duplicated(), "valve"].iloc[0]
            raise DataError(f"{p}: column 'valve' lists {dup!r} twice")
        df = df.sort_values("valve", kind="stable").reset_index(drop=True)
        with self._lock:
            self._summary = (stamp, df)
        return df

    def _window_table(self, valve: str) -> pd.DataFrame:
        p = windows_path(self.path, valve)
        stamp = file_stamp(p)
        with self._lock:
            hit = self._windows.get(valve)
        if hit is not None and hit[0] == stamp:
            return hit[1]
        if stamp is None:
            df = pd.DataFrame({c: np.zeros(0) for c in _WINDOW_COLS})
        else:
            try:
                df = _read_windows(p).to_pandas()
            except (OSError, ValueError, KeyError) as exc:
                raise DataError(f"{p}: not a readable window table ({exc})") from None
            df = df.sort_values("end_time_s", kind="stable").reset_index(drop=True)
        with self._lock:
            self._windows[valve] = (stamp, df)
        return df

    def _status(self, r: Mapping[Any, Any]) -> dict[str, Any]:
        code = _value(r["status_code"])
        if r["state"] != "done" or code is None:
            return dict(NOT_SCORED)
        return status_info(NE107(int(code)))

    def _diagnosis(self, r: Mapping[Any, Any]) -> dict[str, Any] | None:
        if not all(c in r for c in _DIAGNOSIS):
            return None
        d = {c.removeprefix("diagnosis_"): _value(r[c]) for c in _DIAGNOSIS}
        return d if d["fault"] is not None else None

    def _last_window(self, valve: str) -> dict[str, Any] | None:
        """The valve's last window (``fleet detect`` writes them in order), read alone."""
        p = windows_path(self.path, valve)
        stamp = file_stamp(p)
        with self._lock:
            hit = self._last.get(valve)
        if hit is not None and hit[0] == stamp:
            return hit[1]
        last = None
        if stamp is not None:
            try:
                t = _read_windows(p)
            except (OSError, ValueError, KeyError) as exc:
                raise DataError(f"{p}: not a readable window table ({exc})") from None
            if t.num_rows:
                x = t.slice(t.num_rows - 1).to_pylist()[0]
                x = {**x, "seq": t.num_rows, "end_unix": float(x["end_time_s"])}
                x |= {k: np.nan if x[k] is None else x[k] for k in (*SERIES, "energy_residual")}
                last = window_facts(x, None)
        with self._lock:
            self._last[valve] = (stamp, last)
        return last

    def _row(self, r: Mapping[Any, Any]) -> dict[str, Any]:
        valve = str(r["valve"])
        last = self._last_window(valve) if r["state"] == "done" else None
        status = self._status(r)
        reason = _value(r.get("reason"))
        reasons = [str(reason)] if reason else []
        if status["status"] == "maintenance_required":
            reasons.append(f"{int(r['faulty'])} of {int(r['windows'])} windows faulty")
        return {
            "valve": valve,
            **status,
            "reasons": reasons,
            "alarm_state": None,
            "alarm_active": False,
            "shelved_until": None,
            "chattering": False,
            "windows": _value(r["windows"]) or 0,
            "last_window": last,
            "updated_at": None,
            "state": str(r["state"]),
            "faulty": _value(r.get("faulty")),
            "max_ratio": _num(r.get("max_ratio")),
            "alarm_time": _value(r.get("alarm_time")),
            "diagnosis": self._diagnosis(r),
            "signal_problem": None,
            "signal": None,
            "beneath": None,
            "tags": self.tags.get(valve),
        }

    def fleet(self, now: float) -> list[dict[str, Any]]:
        """One row per valve, shaped as :meth:`StoreReader.fleet`'s, and its diagnosis."""
        return [_aged(r, now) for r in self.fleet_rows()]

    def fleet_rows(self) -> list[dict[str, Any]]:
        """The rows of :meth:`fleet` without ``age_s``: the same list while nothing changed."""
        stamp = self.version()
        with self._lock:
            hit = self._rows
        if hit is not None and hit[0] == stamp:
            return hit[1]
        rows = [self._row(r) for r in self.summary().to_dict("records")]
        with self._lock:
            self._rows = (stamp, rows)
        return rows

    def valve(self, _store: object, name: str) -> dict[str, Any]:
        """One valve's summary row, diagnosis and receipt note (``_store`` is unused)."""
        s = self.summary()
        hit = s[s["valve"] == check_valve_name(name)]
        if hit.empty:
            raise DataError(f"the results have no valve {name!r} ({len(s)} valves)")
        r = hit.to_dict("records")[0]
        row = self._row(r)
        summary = {c: _value(r[c]) for c in s.columns}
        return {
            **row,
            "source": "fleet",
            "summary": summary,
            "diagnosis_note": self._receipt_note(row["valve"]),
            "model": None,
        }

    def _receipt_note(self, valve: str) -> str | None:
        p = receipt_path(self.path, valve)
        try:
            result = json.loads(p.read_text()).get("result") or {}
        except (OSError, ValueError, AttributeError):
            return None
        note = result.get("diagnosis_note") if isinstance(result, dict) else None
        return note if isinstance(note, str) else None

    def windows(
        self, name: str, since: float | None, until: float | None, points: int
    ) -> dict[str, Any]:
        """The valve's windows ending in ``[since, until)``, as :meth:`StoreReader.windows`.

        Without ``since`` the span starts before the first window: a batch result is
        shown whole.
        """
        if not self.has_valve(name):
            raise DataError(f"the results have no valve {name!r}")
        df = self._window_table(name)
        t = df["end_time_s"].to_numpy(dtype=np.float64)
        first = float(t[0]) if t.size else None
        last = float(t[-1]) if t.size else None
        if until is None:
            until = (last if last is not None else 0.0) + 1e-3
        if since is None:
            since = until - 86400.0 if first is None else first - 0.02 * (until - first) - 1e-3
            since = max(since, EARLIEST)
        check_param(
            "windows", "since", since < until, f"before until ({to_datetime(until)})", since
        )
        cols = {k: df[k].to_numpy(dtype=np.float64) for k in SERIES}
        cols["residual_limit_pct"] = residual_limits_pct(
            df["energy_residual"].to_numpy(dtype=np.float64),
            cols["score"],
            cols["threshold"],
            cols["residual_rms_pct"],
        )
        faulty = df["faulty"].to_numpy(dtype=bool)
        return windows_body(name, t, cols, faulty, since, until, points)

    def trace(
        self, name: str, since: float | None, until: float | None, points: int
    ) -> dict[str, Any]:
        """Refused: a results directory keeps window verdicts, not the samples."""
        raise DataError(
            f"fleet results keep no position trace of {name!r}: "
            "the trace is stored by a monitor (serve its store)"
        )

    def health(self, name: str, since: float | None, until: float | None) -> dict[str, Any]:
        """The residual's trend over the windows (results keep no samples for the rest)."""
        from ._health import residual_projection

        if not self.has_valve(name):
            raise DataError(f"the results have no valve {name!r}")
        df = self._window_table(name)
        t = df["end_time_s"].to_numpy(dtype=np.float64)
        if until is None:
            until = (float(t[-1]) if t.size else 0.0) + 1e-3
        if since is None:
            since = max(EARLIEST, float(t[0]) - 1e-3 if t.size else until - 86400.0)
        check_param("health", "since", since < until, f"before until ({to_datetime(until)})", since)
        span = (t >= since) & (t < until)
        cols = {k: df[k].to_numpy(dtype=np.float64)[span] for k in _LIMIT_COLS}
        lim = residual_limits_pct(
            cols["energy_residual"], cols["score"], cols["threshold"], cols["residual_rms_pct"]
        )
        finite = lim[np.isfinite(lim)]
        return {
            "valve": name,
            "since": to_datetime(since),
            "until": to_datetime(until),
            "since_unix": since,
            "until_unix": until,
            "position_range": None,
            "position_range_known": False,
            "health": None,
            "signature": None,
            "note": "fleet results keep window verdicts, not the samples",
            "projection": residual_projection(
                t[span],
                cols["residual_rms_pct"],
                float(np.median(finite)) if finite.size else None,
            ),
        }

    def alarms(self, include_normal: bool = False) -> list[dict[str, Any]]:
        """None: a results directory has no alarms (see :data:`NO_ALARMS`)."""
        return []

    def max_shelve_s(self, name: str) -> float:
        """Refused: a results directory has no alarm to shelve."""
        raise DataError(READ_ONLY)


def _read_windows(p: Path) -> pa.Table:
    """A window table's columns the dashboard shows; a missing residual rms is all null."""
    f = pq.ParquetFile(p)
    names = set(f.schema_arrow.names)
    missing = [c for c in _WINDOW_COLS if c not in names and c not in _OPTIONAL]
    if missing:
        raise KeyError(f"no column {missing[0]!r}")
    t = f.read(columns=[c for c in _WINDOW_COLS if c in names])
    for c in _OPTIONAL:
        if c not in names:
            t = t.append_column(c, pa.nulls(t.num_rows, pa.float64()))
    return t.select(_WINDOW_COLS)


def _finite(a: np.ndarray) -> list[float | None]:
    return [None if not math.isfinite(v) else v for v in a.tolist()]


def _valid_name(name: str) -> bool:
    try:
        check_valve_name(name)
    except Exception:
        return False
    return True


def _aged(row: dict[str, Any], now: float) -> dict[str, Any]:
    last = row["last_window"]
    return {**row, "age_s": None if last is None else max(0.0, now - last["end_unix"])}


def open_source(
    path: str | Path,
    models: Mapping[str, Mapping[str, Any]] | None = None,
    tags: Mapping[str, Mapping[str, str]] | None = None,
    ranges: Mapping[str, tuple[float, float]] | None = None,
) -> DataSource:
    """The reader of ``path``: fleet results if it has a summary or a loop table, else a
    monitor's store.

    Raises
    ------
    DataError
        One line, if ``path`` is neither, or is one but cannot be read.
    """
    if is_fleet_results(path) or is_loop_results(path):
        return FleetResultsReader(path, tags)
    try:
        return StoreReader(path, models, tags, ranges)
    except DataError as exc:
        raise _neither(path, exc) from None


def _neither(path: str | Path, store_error: Exception) -> DataError:
    """The one-line error for a folder that is neither a store nor fleet results."""
    p = Path(path)
    if not p.exists():
        return DataError(f"{path} is not a valvewatch store or fleet results (it does not exist)")
    if not p.is_dir():
        return DataError(f"{path} is not a valvewatch store or fleet results (it is a file)")
    if os.access(p, os.R_OK) and not any(p.glob("journal.sqlite*")):
        return DataError(
            f"{path} is neither a valvewatch store (no journal.sqlite) nor a fleet results "
            f"directory (no {SUMMARY_FILE} or {LOOPS_FILE}, written by 'valvewatch fleet detect' "
            "or 'fleet loop-check')"
        )
    return DataError(str(store_error))
