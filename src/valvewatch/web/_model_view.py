"""A valve's model as a valve engineer reads it: the healthy valve's facts, in words.

A model's facts (:func:`valvewatch.model.model_facts`, what ``model-info`` prints) hold
about a hundred keys; the valve page shows the few that say what "healthy" means for this
valve (the physical fit's friction, stroke time, time constant and input offset; the
predictor's fit; the records it was trained on and their dates; the detector's
false-alarm rate and window), each as ``(label, text)``. The raw keys stay one click away.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import PurePath
from typing import Any

__all__ = ["healthy_facts"]


def _num(x: Any) -> float | None:
    return float(x) if isinstance(x, int | float) and math.isfinite(x) else None


def _interval(d: Mapping[str, Any], key: str, scale: float, unit: str) -> str:
    iv = d.get(key)
    if not (isinstance(iv, list | tuple) and len(iv) == 2):
        return ""
    lo, hi = (_num(v) for v in iv)
    if lo is None or hi is None:
        return ""
    return f" (95 % interval {lo * scale:.3g} to {hi * scale:.3g}{unit})"


def _physical(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    rows = []
    f = _num(p.get("friction"))
    if f is not None:
        rows.append(
            (
                "friction",
                f"{100 * f:.2g} % of stroke" + _interval(p, "friction_interval", 100, " %"),
            )
        )
    ts = _num(p.get("stroke_time_s"))
    if ts is not None:
        rows.append(
            ("stroke time", f"{ts:.3g} s" + _interval(p, "stroke_time_interval_s", 1, " s"))
        )
    tc = _num(p.get("time_constant_s"))
    if tc is not None:
        rows.append(
            ("time constant", f"{tc:.3g} s" + _interval(p, "time_constant_interval_s", 1, " s"))
        )
    off = _num(p.get("offset"))
    lo, hi = _num(p.get("input_low_kpa")), _num(p.get("input_high_kpa"))
    if off is not None:
        span = (hi - lo) if lo is not None and hi is not None else None
        text = f"{100 * off:.2g} % of the input span"
        if span is not None:
            text += f" ({off * span:+.2g} kPa)"
        rows.append(("input offset", text))
    rms = _num(p.get("residual_rms"))
    if rms is not None:
        rows.append(("physical fit's residual", f"{100 * rms:.2g} % of stroke rms"))
    return rows


def _record(r: Mapping[str, Any] | None) -> str | None:
    if not isinstance(r, Mapping):
        return None
    name = PurePath(str(r.get("file") or "?")).name
    n = r.get("samples")
    when = ""
    t0, t1 = r.get("start_time"), r.get("end_time")
    if isinstance(t0, str) and isinstance(t1, str):
        when = f", {t0[:16].replace('T', ' ')} to {t1[:16].replace('T', ' ')}"
    else:
        s0, s1 = _num(r.get("start_s")), _num(r.get("end_s"))
        if s0 is not None and s1 is not None:
            when = f", {s0:g} s to {s1:g} s"
    count = f" ({n} samples{when})" if isinstance(n, int) else when
    return name + count


def _detector(det: Mapping[str, Any]) -> list[tuple[str, str]]:
    rows = []
    far = _num(det.get("false_alarm_rate"))
    if far is not None:
        rows.append(("false-alarm rate", f"{100 * far:.2g} % of healthy windows"))
    w, dt = det.get("window"), _num(det.get("dt"))
    if isinstance(w, int):
        text = f"{w} samples" + (f" ({w * dt:.3g} s)" if dt is not None else "")
        rows.append(("window", text))
    rule, stat = det.get("rule"), det.get("statistic")
    if isinstance(rule, str):
        rows.append(("rule", rule + (f", {stat} statistic" if isinstance(stat, str) else "")))
    return rows


def healthy_facts(facts: Mapping[str, Any] | None) -> list[tuple[str, str]]:
    """The healthy valve's facts of a model as ``(label, text)`` rows (empty without one).

    >>> healthy_facts({"physical": {"friction": 0.05, "stroke_time_s": 2.0},
    ...                "fit": {"validation_fit_pct": 98.99},
    ...                "detector": {"false_alarm_rate": 0.01, "window": 160, "dt": 0.1}})
    ... # doctest: +NORMALIZE_WHITESPACE
    [('friction', '5 % of stroke'), ('stroke time', '2 s'),
     ('fit', '99.0 % (free-run, on the validation record)'),
     ('false-alarm rate', '1 % of healthy windows'), ('window', '160 samples (16 s)')]
    """
    if not facts:
        return []
    rows: list[tuple[str, str]] = []
    phys = facts.get("physical")
    if isinstance(phys, Mapping):
        rows += _physical(phys)
    fit = facts.get("fit")
    if isinstance(fit, Mapping):
        pct = _num(fit.get("validation_fit_pct"))
        if pct is not None:
            rows.append(("fit", f"{pct:.1f} % (free-run, on the validation record)"))
    dm = facts.get("data_mapping")
    if isinstance(dm, Mapping):
        for key, label in (("train", "trained on"), ("validation", "validated on")):
            text = _record(dm.get(key))
            if text:
                rows.append((label, text))
    det = facts.get("detector")
    if isinstance(det, Mapping):
        rows += _detector(det)
    model = facts.get("model")
    if isinstance(model, str):
        rows.append(("model file", PurePath(model).name))
    return rows
