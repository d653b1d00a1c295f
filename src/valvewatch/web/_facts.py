"""A stored window, a valve's signals and its NE 107 status as the pages show them.

Plain functions of the store's rows and states, shared by the monitor's store reader
(:mod:`._data`) and the fleet results reader (:mod:`._fleet_source`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..live import to_datetime
from ..ne107 import NE107
from ._decimate import minmax_decimate
from ._words import plural, residual_limit_pct, signal_words, span_text, verdict_of

__all__ = [
    "decimated_series",
    "fault_facts",
    "finite_list",
    "signal_facts",
    "statistic_of",
    "status_info",
    "trace_note",
    "window_facts",
    "windows_body",
]


def status_info(status: NE107) -> dict[str, Any]:
    """The NE 107 status as the pages show it: key, code and label."""
    return {"status": status.key, "status_code": int(status), "status_label": status.label}


def _num(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


def _text(x: object) -> str | None:
    return x if isinstance(x, str) else None


def finite_list(a: np.ndarray) -> list[float | None]:
    return [None if not math.isfinite(v) else v for v in a.tolist()]


def decimated_series(d: Any, keys: Any) -> dict[str, dict[str, list[float | None]]]:
    """Each series ``keys`` of the decimation ``d`` as its ``min``, ``max`` and ``mean``
    per point, a value that is not finite as None (JSON has no NaN)."""
    return {
        k: {
            "min": finite_list(d.lo[k]),
            "max": finite_list(d.hi[k]),
            "mean": finite_list(d.mean[k]),
        }
        for k in keys
    }


def windows_body(
    name: str,
    t: np.ndarray,
    series: dict[str, np.ndarray],
    faulty: np.ndarray,
    since: float,
    until: float,
    points: int,
) -> dict[str, Any]:
    """The ``/api/valves/{name}/windows`` answer: windows ending at ``t`` (sorted, s), their
    :data:`SERIES` and verdicts in ``[since, until)``, min/max-decimated to ``points``."""
    first = float(t[0]) if t.size else None
    last = float(t[-1]) if t.size else None
    d = minmax_decimate(t, {**series, "faulty": faulty}, since, until, points)
    out: dict[str, Any] = {
        "valve": name,
        "since": to_datetime(since),
        "until": to_datetime(until),
        "since_unix": since,
        "until_unix": until,
        "first_unix": first,
        "last_unix": last,
        "windows": int(d.count.sum()),
        "points": int(d.t.size),
        "decimated": bool(d.t.size < d.count.sum()),
        "t": d.t.tolist(),
        "count": d.count.tolist(),
        "faulty": d.hi["faulty"].astype(bool).tolist(),
    }
    for k in series:
        out[k] = {"min": finite_list(d.lo[k]), "max": finite_list(d.hi[k])}
    return out


def signal_facts(st: Any) -> dict[str, Any]:
    """A valve's signal problem in words, its last data time, and what lies beneath.

    ``signal_problem`` is the monitor's (``stale``, ``missing``, ``bad`` or None) and
    ``signal`` its words (``signals lost``); ``last_sample_time`` (and ``_unix``) is the
    source time of the last sample judged. While the signals are lost the NE 107 status
    is Failure whatever else holds, so ``beneath`` gives the status that the valve's own
    condition gives (a confirmed fault alarm is Maintenance required), or None.
    """
    si = st.status_inputs or {}
    problem = si.get("signal_problem")
    beneath = None
    if problem is not None:
        from ..live import AlarmState

        a = st.alarm
        if a.active and a.state not in (AlarmState.SHELVED, AlarmState.SUPPRESSED):
            beneath = {
                **status_info(NE107.MAINTENANCE_REQUIRED),
                "reasons": [f"fault alarm {a.state.value}"],
            }
    return {
        "signal_problem": problem,
        "signal": signal_words(problem),
        "last_sample_time": to_datetime(st.last_sample_time),
        "last_sample_unix": st.last_sample_time,
        "beneath": beneath,
    }


def statistic_of(model: Mapping[str, Any] | None) -> str | None:
    """The rule's statistic in a model's facts (``detector.statistic``), if it names one."""
    det = None if model is None else model.get("detector")
    stat = det.get("statistic") if isinstance(det, Mapping) else None
    return stat if isinstance(stat, str) else None


def window_facts(r: Mapping[str, Any], statistic: str | None) -> dict[str, Any]:
    """A stored window as the pages show it: its numbers, the residual limit that its
    threshold sets (:func:`~._words.residual_limit_pct`) and its verdict in words."""
    end = float(r["end_unix"])
    out = {
        "seq": int(r["seq"]),
        "end_time": to_datetime(end),
        "end_unix": end,
        "score": _num(float(r["score"])),
        "threshold": _num(float(r["threshold"])),
        "residual_rms_pct": _num(float(r["residual_rms_pct"])),
        "faulty": bool(r["faulty"]),
    }
    er = r.get("energy_residual")
    score, thr, rms = (_num(float(r[k])) for k in ("score", "threshold", "residual_rms_pct"))
    out["residual_limit_pct"] = residual_limit_pct(
        None if er is None else float(er), score, thr, rms, statistic
    )
    out["verdict"] = verdict_of(r)
    return out


def fault_facts(r: Any) -> dict[str, Any]:
    """A faulty window of a valve's history (``t``: its end, Unix s) with its diagnosis."""
    size = r["diagnosis_size"]
    return {
        "seq": int(r["seq"]),
        "end_time": to_datetime(float(r["t"])),
        "score": _num(float(r["score"])),
        "threshold": _num(float(r["threshold"])),
        "fault": _text(r["diagnosis_fault"]),
        "size": None if not isinstance(size, float) or not math.isfinite(size) else size,
        "unit": _text(r["diagnosis_unit"]),
        "diagnosis": _text(r["diagnosis"]),
    }


def trace_note(stored: bool, too_long: bool, tr: Any, max_span_s: float) -> str | None:
    """Why a span has no samples to show (None: it has some); ``too_long``: the span is
    longer than ``max_span_s``."""
    if not stored:
        return "no trace stored (windows judged before traces were kept)"
    if too_long:
        return (
            f"the span is longer than {max_span_s / 86400:g} d: zoom in to see "
            "the measured and predicted position"
        )
    if tr is None or tr.size == 0:
        return "no samples stored in this span"
    return None


def alarm_rules(cfg: Any) -> list[tuple[str, str]]:
    """A valve's alarm configuration (:class:`~valvewatch.live.AlarmConfig`) in words, as
    the valve page shows it: what raises, clears, latches, counts as chatter and may be
    shelved."""
    latching = "yes: held after its condition clears, until acknowledged"
    span = span_text(float(cfg.chatter_span_s))
    chatter = f"{plural(cfg.chatter_count, 'activation')} within {span}"
    return [
        ("priority", str(cfg.priority)),
        ("raised", f"when {cfg.on_count} of the last {cfg.on_window} windows are faulty"),
        ("cleared", f"after {plural(cfg.off_delay, 'normal window')} in a row"),
        ("latching", latching if cfg.latching else "no"),
        ("chattering", f"at {chatter}"),
        ("longest shelve", span_text(float(cfg.max_shelve_s))),
    ]
