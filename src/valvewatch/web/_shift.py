"""The shift report of a monitor's store: what happened over a span, for the hand-over.

Four parts, each read from the store through its public readers:

- the **alarms** of the shift: every journal row in the span (state changes, operator
  actions with who acted, notes), grouped by valve, with each alarm's state now;
- the **valves by status**: the NE 107 status of every valve now, worst first;
- the **faults found**: the faulty windows in the span per valve, their first and last
  time, the largest residual, and the newest diagnosis in words;
- the **signal problems**: valves whose signals are lost, missing or bad now, and since
  when (the last sample judged).

:func:`shift_report` gathers them; the dashboard's ``/report`` page and ``valvewatch
serve STORE --shift-report FILE`` render them with one template.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..live import PRECEDENCE, to_datetime
from ._data import StoreReader, status_info
from ._words import plural, signal_words

__all__ = ["DEFAULT_SHIFT_S", "shift_report"]

#: A shift's length when a report names no start, s.
DEFAULT_SHIFT_S = 8 * 3600.0


def _journal(store: Any, since: float, until: float) -> dict[str, list[dict[str, Any]]]:
    rows: dict[str, list[dict[str, Any]]] = {}
    for j in store.journal(since=since):
        if j.time >= until:
            continue
        d = j.to_dict()
        d["time_unix"] = j.time
        rows.setdefault(j.valve, []).append(d)
    return rows


def _faults(store: Any, since: float, until: float) -> list[dict[str, Any]]:
    h = store.history(None, since=since, until=until)
    if h.empty:
        return []
    bad = h[h["faulty"].to_numpy(dtype=bool)]
    out = []
    for valve, g in bad.groupby("valve", sort=True):
        t = g["end_time"].astype("int64").to_numpy() / 1e6
        diag = [d for d in g["diagnosis"].tolist() if isinstance(d, str) and d]
        rms = g["residual_rms_pct"].to_numpy(dtype=np.float64)
        top = float(np.nanmax(rms)) if np.isfinite(rms).any() else None
        out.append(
            {
                "valve": str(valve),
                "windows": len(g),
                "windows_text": plural(len(g), "faulty window"),
                "first_unix": float(t.min()),
                "last_unix": float(t.max()),
                "largest_residual_pct": top,
                "diagnosis": diag[-1] if diag else None,
            }
        )
    return out


def shift_report(
    reader: StoreReader, since: float, until: float, now: float | None = None
) -> dict[str, Any]:
    """What a store says about the span ``[since, until)``, Unix s, for a shift report.

    Returns
    -------
    dict
        ``since``, ``until`` (Unix s), ``alarms`` (per valve with rows in the span:
        ``valve``, ``state``, ``priority``, ``rows``), ``by_status`` (per NE 107 status,
        worst first: ``status``, ``label``, ``valves``), ``faults`` (see the module
        notes), ``signals`` (``valve``, ``signal``, ``since_unix``), ``valves`` (the count)
        and ``counts`` (the headings' words: "2 alarms", "1 valve").
    """
    with reader.open() as store:
        journal = _journal(store, since, until)
        faults = _faults(store, since, until)
        states = {v: store.state(v) for v in store.valves()}
    by: dict[str, list[str]] = {s.key: [] for s in PRECEDENCE}
    signals = []
    for v, st in states.items():
        assert st is not None
        by[st.status.key].append(v)
        problem = (st.status_inputs or {}).get("signal_problem")
        if problem is not None:
            t = st.last_sample_time
            signals.append(
                {
                    "valve": v,
                    "signal": signal_words(problem),
                    "since_unix": t if t is not None and math.isfinite(t) else None,
                    "alarm": st.alarm.state.value,
                }
            )
    alarms = [
        {
            "valve": v,
            "state": states[v].alarm.state.value,  # type: ignore[union-attr]
            "priority": states[v].alarm_config.priority,  # type: ignore[union-attr]
            "rows": rows,
        }
        for v, rows in sorted(journal.items())
        if v in states
    ]
    by_status = [
        {**status_info(s), "label": s.label, "valves": by[s.key], "count": len(by[s.key])}
        for s in PRECEDENCE
    ]
    changes = sum(len(a["rows"]) for a in alarms)
    return {
        "since": since,
        "until": until,
        "since_time": to_datetime(since),
        "until_time": to_datetime(until),
        "now": now,
        "valves": len(states),
        "alarms": alarms,
        "by_status": by_status,
        "faults": faults,
        "signals": signals,
        "counts": {
            "alarms": plural(len(alarms), "valve")
            + " with alarm activity, "
            + plural(changes, "journal row"),
            "faults": plural(len(faults), "valve") + " with faulty windows",
            "signals": plural(len(signals), "valve") + " with a signal problem",
            "valves": plural(len(states), "valve"),
        },
    }


def status_rows(report: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The report's statuses that hold at least one valve."""
    return [s for s in report["by_status"] if s["count"]]
