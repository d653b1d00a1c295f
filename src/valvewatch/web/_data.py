"""What the dashboard shows, read from a monitor's store (no web framework here).

:class:`StoreReader` opens the store afresh for each request (SQLite connections are
not shared between the server's threads; WAL lets it read while the monitor writes)
and keeps two caches keyed by each valve's committed window number, so a page reload
reads only what the monitor committed since: the last window of every valve (the
fleet view), and the whole window history of the few valves last looked at (the
trends).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from numpy.typing import ArrayLike

from .._errors import DataError, check_param
from ..live import (
    PRIORITIES,
    TRACES_DIR,
    WINDOWS_DIR,
    Store,
    check_valve_name,
    list_window_parts,
    to_datetime,
)
from ..ne107 import NE107
from ._decimate import minmax_decimate
from ._facts import (
    alarm_rules,
    decimated_series,
    fault_facts,
    signal_facts,
    statistic_of,
    status_info,
    trace_note,
    window_facts,
    windows_body,
)
from ._source import Capabilities, NoLoops
from ._watch import StoreVersion
from ._words import reason_words, residual_limits_pct

__all__ = [
    "EARLIEST",
    "LATEST",
    "MAX_POINTS",
    "MAX_TRACE_SPAN_S",
    "NO_STATUS",
    "SERIES",
    "TRACE_SERIES",
    "StoreReader",
    "signal_facts",
    "statistic_of",
    "status_info",
    "window_facts",
    "windows_body",
]

#: Series of the trend endpoint: stored window column -> its name in the JSON.
SERIES = ("score", "threshold", "residual_rms_pct")
#: The most pixel columns a trend request may ask for.
MAX_POINTS = 5000
#: Journal rows shown on a valve page (newest).
JOURNAL_ROWS = 200
#: Series of the trace endpoint (engineering units; residual = position - predicted).
TRACE_SERIES = ("input", "position", "predicted", "residual")
#: The longest span of samples a trace request may ask for, s (zoom in for longer spans).
MAX_TRACE_SPAN_S = 2 * 86400.0
#: The trace's span when a request names none, s (ending at the last committed sample).
TRACE_DEFAULT_S = 3600.0
_DIAG_COLS = ("diagnosis_fault", "diagnosis_size", "diagnosis_unit", "diagnosis")
_LAST_COLS = [
    "seq",
    "end_time",
    "energy_residual",
    "score",
    "threshold",
    "residual_rms_pct",
    "faulty",
]
#: Window columns read when a part has them (the verdict words came later).
_OPTIONAL_COLS = ("verdict",)
#: Valves whose whole history is kept in memory.
_HISTORY_CACHE = 4
#: The earliest and the latest time a span may name, Unix s: 0001-01-01T00:00:00Z and
#: 9999-12-31T23:59:59Z, the years a date-time can be written in.
EARLIEST = -62135596800.0
LATEST = 253402300799.0
#: What a monitor's store can do (see :class:`~._source.Capabilities`).
STORE_CAPABILITIES = Capabilities(
    live=True, alarms=True, actions=True, trace=True, what="store", has="the store has"
)


#: The status key of a valve without an NE 107 status (fleet results whose processing
#: failed).
NO_STATUS = "none"


def _unix(ts: pd.Series) -> np.ndarray:
    return ts.astype("int64").to_numpy() / 1e6


class StoreReader(NoLoops):
    """Reads a store for the dashboard; safe to share between threads.

    The fleet view is kept as long as the store's data version
    (:class:`~valvewatch.web._watch.StoreVersion`) stays the same, so asking for an
    unchanged fleet again costs one PRAGMA instead of reading every valve's state.

    Parameters
    ----------
    path : str or path-like
        The store directory (a :class:`DataError` if it is not a store).
    models : mapping of str to dict, optional
        Each valve's model facts (:func:`valvewatch.model.model_facts`), shown on its
        page.
    tags : mapping of str to dict, optional
        Each valve's tag metadata (``description``, ``service``, ``area``, ``unit``),
        shown on its tile and page.
    ranges : mapping of str to (float, float), optional
        Each valve's position at 0 % and 100 % of stroke, engineering units (the
        monitor configuration's ``position_range``; default 0..100).
    """

    def __init__(
        self,
        path: str | Path,
        models: Mapping[str, Mapping[str, Any]] | None = None,
        tags: Mapping[str, Mapping[str, str]] | None = None,
        ranges: Mapping[str, tuple[float, float]] | None = None,
    ) -> None:
        self.path = Path(path)
        self.models = dict(models or {})
        self.tags = {k: dict(v) for k, v in (tags or {}).items()}
        self.ranges = dict(ranges or {})
        with self.open():
            pass
        self._lock = threading.Lock()
        # one fleet read at a time: a request during the start-up read waits for it and
        # then finds the cache full, instead of reading every valve a second time
        self._fleet_lock = threading.Lock()
        self._last: dict[str, tuple[int, dict[str, Any] | None]] = {}
        self._hist: OrderedDict[str, tuple[tuple[int, int], pd.DataFrame]] = OrderedDict()
        self.version = StoreVersion(self.path)
        self._fleet_rows: tuple[int, list[dict[str, Any]]] | None = None

    capabilities = STORE_CAPABILITIES

    def close(self) -> None:
        """Close the version probe's connection."""
        self.version.close()

    def has_valve(self, name: str) -> bool:
        """Whether the store knows valve ``name`` (checked as a valve name)."""
        check_valve_name(name)
        with self.open() as store:
            return store.state(name) is not None

    def open(self) -> Store:
        """A new connection to the store (close it, or use it in ``with``)."""
        return Store(self.path)

    # --- the fleet -------------------------------------------------------------------

    def _last_window(self, valve: str, seq: int) -> dict[str, Any] | None:
        with self._lock:
            hit = self._last.get(valve)
        if hit is not None and hit[0] == seq:
            return hit[1]
        row = None
        df: Any = self._last_part(valve, seq)
        if df is not None:
            df = df[df["seq"] <= seq]
            if not df.empty:
                r = df.loc[df["seq"].idxmax()].to_dict()
                r["end_unix"] = float(r["end_time"].value) / 1e9
                row = window_facts(r, statistic_of(self.models.get(valve)))
        with self._lock:
            self._last[valve] = (seq, row)
        return row

    def _last_part(self, valve: str, seq: int) -> pd.DataFrame | None:
        """The valve's last committed part, or None (listed again if a compaction took it)."""
        for attempt in range(5):
            parts = [p for p in list_window_parts(self.path / WINDOWS_DIR, valve) if p[1] <= seq]
            if not parts:
                return None
            try:
                f = pq.ParquetFile(parts[-1][0])
                names = set(f.schema_arrow.names)
                cols = _LAST_COLS + [c for c in _OPTIONAL_COLS if c in names]
                return f.read(columns=cols).to_pandas()
            except FileNotFoundError:
                if attempt == 4:
                    raise
        return None  # pragma: no cover

    def fleet(self, now: float) -> list[dict[str, Any]]:
        """One row per valve: NE 107 status, alarm, and the last window's verdict."""
        return [
            {**r, "age_s": None if w is None else max(0.0, now - w["end_unix"])}
            for r in self.fleet_rows()
            for w in (r["last_window"],)
        ]

    def fleet_rows(self) -> list[dict[str, Any]]:
        """The rows of :meth:`fleet` without ``age_s``: the same list while nothing changed."""
        with self._fleet_lock:
            version = self.version()  # before reading: a commit meanwhile reads again
            hit = self._fleet_rows
            if hit is None or hit[0] != version:
                hit = (version, self._fleet())
                self._fleet_rows = hit
        return hit[1]

    def _fleet(self) -> list[dict[str, Any]]:
        out = []
        with self.open() as store:
            states = [store.state(v) for v in store.valves()]
            raised = {r["valve"]: r for r in store.alarms()}  # cause, action, onset
        for st in states:
            assert st is not None
            a, r = st.alarm, raised.get(st.valve, {})
            out.append(
                {
                    "valve": st.valve,
                    **status_info(st.status),
                    "reasons": [reason_words(r) for r in st.reasons],
                    "alarm_state": a.state.value,
                    "alarm_active": a.active,
                    "shelved_until": to_datetime(a.shelved_until),
                    "chattering": a.chattering(st.alarm_config),
                    **{f"alarm_{k}": r.get(k) for k in ("cause", "action", "onset")},
                    "windows": st.window_seq,
                    "last_window": self._last_window(st.valve, st.window_seq),
                    "updated_at": to_datetime(st.updated_at),
                    **signal_facts(st),
                    "tags": self.tags.get(st.valve),
                }
            )
        return out

    # --- one valve -------------------------------------------------------------------

    def valve(self, store: Store, name: str) -> dict[str, Any]:
        """The valve's state and its newest journal rows (a :class:`DataError` if unknown)."""
        st = store.state(check_valve_name(name))
        if st is None:
            known = len(store.valves())
            raise DataError(f"the store has no valve {name!r} ({known} valves)")
        journal = store.journal(name)[-JOURNAL_ROWS:]
        return {
            "valve": name,
            **status_info(st.status),
            "reasons": [reason_words(r) for r in st.reasons],
            "alarm": {**st.alarm.to_dict(), "state": st.alarm.state.value},
            "alarm_config": alarm_rules(st.alarm_config),
            "windows": st.window_seq,
            "last_sample_time": to_datetime(st.last_sample_time),
            "journal": [j.to_dict() for j in reversed(journal)],
            "model": self.models.get(name),
            "priority": st.alarm_config.priority,
            "last_fault": self.last_fault(store, name, st.window_seq),
            "last_window": self._last_window(name, st.window_seq),
            **signal_facts(st),
            "tags": self.tags.get(name),
        }

    def _history(self, store: Store, valve: str, seq: int) -> pd.DataFrame:
        with self._lock:
            hit = self._hist.get(valve)
        late = store.late_diagnoses(valve)  # a window diagnosed later: read it all again
        if hit is not None and hit[0] == (seq, late):
            return hit[1]
        if hit is not None and hit[0][1] == late and hit[0][0] < seq and not hit[1].empty:
            old = hit[1]
            new = store.history(valve, since=float(old["t"].iloc[-1]))
            new = self._frame(new[new["seq"] > int(old["seq"].iloc[-1])])
            df = pd.concat([old, new], ignore_index=True)
        else:
            df = self._frame(store.history(valve))
        with self._lock:
            self._hist[valve] = ((seq, late), df)
            self._hist.move_to_end(valve)
            while len(self._hist) > _HISTORY_CACHE:
                self._hist.popitem(last=False)
        return df

    @staticmethod
    def _frame(h: pd.DataFrame) -> pd.DataFrame:
        df = pd.DataFrame({"seq": h["seq"].to_numpy(), "t": _unix(h["end_time"])})
        for k in (*SERIES, "energy_residual"):
            df[k] = h[k].to_numpy(dtype=np.float64)
        df["faulty"] = h["faulty"].to_numpy(dtype=bool)
        # None in the windows of a store written before diagnosis (or verdict words)
        for k in (*_DIAG_COLS, *_OPTIONAL_COLS):
            col = h[k] if k in h.columns else pd.Series([None] * len(h), dtype=object)
            df[k] = col.to_numpy(dtype=object)
        return df

    def windows(
        self,
        name: str,
        since: float | None,
        until: float | None,
        points: int,
    ) -> dict[str, Any]:
        """The valve's windows ending in ``[since, until)``, min/max-decimated to ``points``.

        Without ``until`` the span ends after the newest window; without ``since`` it
        starts a day before ``until``, or just before the first window if that is later.
        """
        check_param("windows", "points", 1 <= points <= MAX_POINTS, f"1..{MAX_POINTS}", points)
        with self.open() as store:
            st = store.state(check_valve_name(name))
            if st is None:
                raise DataError(f"the store has no valve {name!r}")
            df = self._history(store, name, st.window_seq)
        t = df["t"].to_numpy()
        first = float(t[0]) if t.size else None
        last = float(t[-1]) if t.size else None
        if until is None:
            until = (last if last is not None else 0.0) + 1e-3
        if since is None:  # a day, or less when all the data fit in less
            since = until - 86400.0
            if first is not None and first > since:
                since = first - 0.02 * (until - first) - 1e-3
            since = max(since, EARLIEST)
        check_param(
            "windows", "since", since < until, f"before until ({to_datetime(until)})", since
        )
        series = {k: df[k].to_numpy(dtype=np.float64) for k in SERIES}
        series["residual_limit_pct"] = residual_limits_pct(
            df["energy_residual"].to_numpy(dtype=np.float64),
            series["score"],
            series["threshold"],
            series["residual_rms_pct"],
            statistic_of(self.models.get(name)),
        )
        faulty = df["faulty"].to_numpy(dtype=bool)
        return windows_body(name, t, series, faulty, since, until, points)

    # --- alarms ----------------------------------------------------------------------

    def max_shelve_s(self, name: str) -> float:
        """The longest a shelve of valve ``name``'s alarm may last, s (its configuration)."""
        with self.open() as store:
            st = store.state(check_valve_name(name))
        if st is None:
            raise DataError(f"the store has no valve {name!r}")
        return float(st.alarm_config.max_shelve_s)

    def alarms(self, include_normal: bool = False) -> list[dict[str, Any]]:
        """The ISA-18.2 alarm list (see :meth:`Store.alarms`), with NE 107 labels."""
        with self.open() as store:
            rows = store.alarms(include_normal=include_normal)
        for r in rows:
            r["reasons"] = [reason_words(x) for x in r["reasons"]]
            r["status_label"] = NE107(r["status_code"]).label
            r["priority_rank"] = PRIORITIES.index(r["priority"]) + 1  # 1 is the highest
        return rows

    # --- the position trace ----------------------------------------------------------

    def trace(
        self,
        name: str,
        since: float | None,
        until: float | None,
        points: int,
    ) -> dict[str, Any]:
        """The valve's samples in ``[since, until)``, min/max-decimated to ``points``.

        Measured input and position, predicted position and the residual, in the
        valve's engineering units. Without ``until`` the span ends after the last
        committed sample; without ``since`` it starts :data:`TRACE_DEFAULT_S` before.
        A span longer than :data:`MAX_TRACE_SPAN_S` gives no samples and a note (zoom
        in); a store without traces (written before they were kept) says so.
        """
        check_param("trace", "points", 1 <= points <= MAX_POINTS, f"1..{MAX_POINTS}", points)
        with self.open() as store:
            st = store.state(check_valve_name(name))
            if st is None:
                raise DataError(f"the store has no valve {name!r}")
            if until is None:
                until = (st.last_sample_time or 0.0) + 1e-3
            if since is None:
                since = max(until - TRACE_DEFAULT_S, EARLIEST)
            check_param(
                "trace", "since", since < until, f"before until ({to_datetime(until)})", since
            )
            stored = bool(list_window_parts(self.path / TRACES_DIR, name))
            too_long = until - since > MAX_TRACE_SPAN_S
            tr = None if too_long or not stored else store.trace(name, since, until)
        out: dict[str, Any] = {
            "valve": name,
            "since": to_datetime(since),
            "until": to_datetime(until),
            "since_unix": since,
            "until_unix": until,
            "stored": stored,
            "note": None,
        }
        out["note"] = trace_note(stored, too_long, tr, MAX_TRACE_SPAN_S)
        t = np.zeros(0) if tr is None else tr.t
        vals: dict[str, ArrayLike] = {k: np.zeros(0) for k in TRACE_SERIES}
        if tr is not None:
            vals = {k: getattr(tr, k).astype(np.float64) for k in TRACE_SERIES}
        d = minmax_decimate(t, vals, since, until, points)
        out |= {
            "samples": int(d.count.sum()),
            "points": int(d.t.size),
            "decimated": bool(d.t.size < d.count.sum()),
            "t": d.t.tolist(),
            "count": d.count.tolist(),
        }
        out |= decimated_series(d, TRACE_SERIES)
        return out

    def health(self, name: str, since: float | None, until: float | None) -> dict[str, Any]:
        """The valve's health figures over ``[since, until)`` (defaults as :meth:`trace`).

        From the stored samples (:func:`~._health.valve_health` and the signature,
        :func:`~._health.signature_cells`; None without samples or over a span longer
        than :data:`MAX_TRACE_SPAN_S`) and from the windows (the residual's trend,
        :func:`~._health.residual_projection`).
        """
        from ._health import residual_projection, signature_cells, valve_health

        with self.open() as store:
            st = store.state(check_valve_name(name))
            if st is None:
                raise DataError(f"the store has no valve {name!r}")
            df = self._history(store, name, st.window_seq)
            if until is None:
                until = max(st.last_sample_time or 0.0, float(df["t"].max()) if len(df) else 0.0)
                until += 1e-3
            if since is None:
                since = max(until - 86400.0, EARLIEST)
            check_param(
                "health", "since", since < until, f"before until ({to_datetime(until)})", since
            )
            stored = bool(list_window_parts(self.path / TRACES_DIR, name))
            too_long = until - since > MAX_TRACE_SPAN_S
            tr = None if too_long or not stored else store.trace(name, since, until)
        rng = self.ranges.get(name, (0.0, 100.0))
        out: dict[str, Any] = {
            "valve": name,
            "since": to_datetime(since),
            "until": to_datetime(until),
            "since_unix": since,
            "until_unix": until,
            "position_range": list(rng),
            "position_range_known": name in self.ranges,
            "health": None,
            "signature": None,
            "note": trace_note(stored, too_long, tr, MAX_TRACE_SPAN_S),
        }
        if tr is not None and tr.size:
            t = tr.t.astype(np.float64)
            out["health"] = valve_health(t, tr.position, position_range=rng).to_dict()
            out["signature"] = signature_cells(tr.input, tr.position, t=t)
        span = (df["t"] >= since) & (df["t"] < until)
        w = df[span]
        limits = residual_limits_pct(
            w["energy_residual"].to_numpy(np.float64),
            w["score"].to_numpy(np.float64),
            w["threshold"].to_numpy(np.float64),
            w["residual_rms_pct"].to_numpy(np.float64),
            statistic_of(self.models.get(name)),
        )
        finite = limits[np.isfinite(limits)]
        limit = float(np.median(finite)) if finite.size else None
        out["projection"] = residual_projection(
            w["t"].to_numpy(np.float64), w["residual_rms_pct"].to_numpy(np.float64), limit
        )
        return out

    def last_fault(self, store: Store, name: str, seq: int) -> dict[str, Any] | None:
        """The valve's newest faulty window with its diagnosis (None: none is faulty)."""
        df = self._history(store, name, seq)
        bad = df[df["faulty"]]
        if bad.empty:
            return None
        return fault_facts(bad.iloc[-1])
