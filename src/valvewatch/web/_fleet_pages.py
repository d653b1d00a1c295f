"""The pages over a fleet results directory: one valve's result, and the empty alarm list.

Same shell, scripts and escaping rules as :mod:`._pages`: no inline script or style,
every text from the results escaped.
"""

from __future__ import annotations

from collections.abc import Mapping
from html import escape
from typing import Any

from ._fleet_source import NO_ALARMS
from ._pages import DASH, SYMBOLS, _common, _layout

__all__ = ["results_alarms_page", "results_valve_page"]

#: Summary columns shown on a valve's page, and their headings.
FACTS = (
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


#: The spans a results valve page offers (of :data:`~._pages.SPANS`): a batch record
#: is hours or days long.
RESULTS_SPANS = ("1h", "6h", "1d")


def _text(x: object, key: str = "") -> str:
    if x is None:
        return DASH
    if key == "faulty_fraction" and isinstance(x, float):
        return f"{100 * x:.1f} %"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x).replace("T", " ").removesuffix("+00:00")


def _diagnosis(v: Mapping[str, Any]) -> str:
    d = v.get("diagnosis")
    note = v.get("diagnosis_note")
    if d is None:
        text = "none: no faulty window" if not v.get("faulty") else "none"
    else:
        size = "" if d["size"] is None else f" {d['size']:.3g} {d['unit'] or ''}".rstrip()
        fault = str(d["fault"])
        text = "unknown fault" if fault == "unknown" else f"{fault.replace('_', ' ')}{size}"
    extra = f'<p class="note">{escape(note)}</p>' if note else ""
    return f'<h2>Diagnosis</h2><p id="diagnosis"><strong>{escape(text)}</strong></p>{extra}'


def results_valve_page(settings: Mapping[str, Any], v: Mapping[str, Any]) -> str:
    """One valve of fleet results: its verdict, window scores against the threshold."""
    name = escape(v["valve"])
    s = v["summary"]
    facts = "".join(
        f"<tr><th>{escape(label)}</th><td>{escape(_text(s.get(k), k))}</td></tr>"
        for k, label in FACTS
        if k in s and (k != "reason" or s[k] is not None)
    )
    spans = "".join(
        f'<button type="button" data-span="{x}">{x}</button>' for x in (*RESULTS_SPANS, "all")
    )
    body = (
        f'<h1>Valve <span id="valve-name">{name}</span> '
        f'<span id="valve-status" class="badge st-{escape(v["status"])}">'
        f'<span class="sym">{SYMBOLS.get(v["status"], DASH)}</span>'
        f"{escape(v['status_label'])}</span></h1>"
        f'<p class="reasons">{escape("; ".join(v["reasons"]))}</p>'
        f'<p class="note">From fleet results <strong>{escape(settings["store"])}</strong>: a'
        " batch result of 'valvewatch fleet detect', shown read-only. It has no alarm"
        " history and no actions.</p>"
        f"{_diagnosis(v)}"
        f'<div class="toolbar spans">Span {spans}<span id="span-label"></span></div>'
        '<p class="note">Drag across a chart to zoom in; double-click to go back to the span.'
        " Long spans are reduced on the server to the least and greatest value per pixel"
        " column.</p>"
        '<h2>Window score against its threshold</h2><div class="chart" id="chart-score">'
        '<canvas></canvas><div class="readout"></div></div>'
        '<h2>Residual rms, % of stroke</h2><div class="chart" id="chart-rms">'
        '<canvas></canvas><div class="readout"></div></div>'
        f'<h2>Result</h2><table class="facts summary">{facts}</table>'
    )
    data = {**_common(settings), "valve": v["valve"]}
    return _layout(
        f"Valve {v['valve']}", body, page="valve", data=data, scripts=["chart.js", "results.js"]
    )


def results_alarms_page(settings: Mapping[str, Any]) -> str:
    """The alarm list over fleet results: a plain statement that there are none."""
    body = f'<h1>Alarms</h1><p id="no-alarms" class="message">{escape(NO_ALARMS)}</p>'
    return _layout("Alarms", body, page="alarms", data=_common(settings))
