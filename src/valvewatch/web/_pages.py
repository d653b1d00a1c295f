"""The dashboard's HTML pages: a shell per page, every stored or requested text escaped.

The pages carry no inline script or style (the server's Content-Security-Policy forbids
both): data reach the scripts in ``data-`` attributes and from the JSON endpoints, and
the scripts put text into the page with ``textContent`` only. The constants the pages
and their scripts share (status symbols and order, trend spans, the most points a trend
asks for, the alarm history's columns) are defined here once and reach the scripts as
the page's ``data-constants`` JSON (:func:`page_constants`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from html import escape
from typing import Any

from ..live import ACTIONS, PRECEDENCE
from ..ne107 import NE107
from ._data import MAX_POINTS, NO_STATUS

__all__ = [
    "JOURNAL_COLUMNS",
    "SPANS",
    "SYMBOLS",
    "alarms_page",
    "error_page",
    "fleet_page",
    "page_constants",
    "valve_page",
]

#: NE 107 status key -> the symbol shown beside its colour and label.
SYMBOLS = {
    NE107.FAILURE.key: "\u2716",  # heavy multiplication x
    NE107.CHECK_FUNCTION.key: "\u25bc",  # down-pointing triangle
    NE107.OFF_SPEC.key: "?",
    NE107.MAINTENANCE_REQUIRED.key: "\u2692",  # hammer and pick
    NE107.NORMAL.key: "\u2714",  # heavy check mark
}
#: Shown for a missing value, and as the symbol of :data:`NO_STATUS`.
DASH = "\u2013"
#: The trend spans a valve page offers, label -> seconds (and "all": the whole record).
SPANS = {"1h": 3600, "6h": 21600, "1d": 86400, "7d": 604800, "30d": 2592000, "1y": 31536000}
#: Columns of the alarm history table (journal keys).
JOURNAL_COLUMNS = ("time", "event", "from_state", "to_state", "cause", "by", "diagnosis")


def page_constants() -> dict[str, Any]:
    """What the scripts need of the constants above, as the pages hand it to them.

    ``symbols`` and ``severity`` (0: the worst, :data:`~valvewatch.live.PRECEDENCE`'s
    order) by status key, ``spans`` in s, ``max_points`` (the most a trend request may
    ask for) and ``journal`` (the alarm history's columns).
    """
    return {
        "symbols": {**SYMBOLS, NO_STATUS: DASH},
        "severity": {
            **{s.key: i for i, s in enumerate(PRECEDENCE)},
            NO_STATUS: len(PRECEDENCE),
        },
        "spans": SPANS,
        "max_points": MAX_POINTS,
        "journal": list(JOURNAL_COLUMNS),
    }


_CONSTANTS = json.dumps(page_constants(), separators=(",", ":"))


def _attrs(data: Mapping[str, object]) -> str:
    return "".join(f' data-{k}="{escape(str(v), quote=True)}"' for k, v in data.items())


def _layout(
    title: str, body: str, *, page: str, data: Mapping[str, object], scripts: Iterable[str] = ()
) -> str:
    here = ' class="here"'
    nav = "".join(
        f'<a href="{href}"{here if key == page else ""}>{label}</a>'
        for key, href, label in (("fleet", "/", "Fleet"), ("alarms", "/alarms", "Alarms"))
    )
    tags = "".join(f'<script src="/static/{s}" defer></script>' for s in ("common.js", *scripts))
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)} · valvewatch</title>"
        '<link rel="stylesheet" href="/static/dashboard.css">'
        f"{tags}</head>"
        f'<body data-page="{page}"{_attrs({**data, "constants": _CONSTANTS})}>'
        f'<header><span class="brand">valvewatch</span><nav>{nav}</nav>'
        '<span id="session"></span></header>'
        f"<main>{body}</main></body></html>\n"
    )


def _common(settings: Mapping[str, Any]) -> dict[str, object]:
    return {
        "store": settings["store"],
        "read-only": "1" if settings["read_only"] else "0",
        "token-required": "1" if settings["token"] else "0",
        "poll-ms": int(settings["poll_s"] * 1000),
        "source": settings.get("source", "store"),
    }


def _legend() -> str:
    items = "".join(
        f'<span class="badge st-{s.key}"><span class="sym">{SYMBOLS[s.key]}</span>'
        f"{escape(s.label)}</span>"
        for s in PRECEDENCE
    )
    return f'<div class="legend" aria-label="NE 107 status">{items}</div>'


def fleet_page(settings: Mapping[str, Any]) -> str:
    """The fleet: a tile per valve, sortable and filterable, refreshed by polling."""
    options = "".join(f'<option value="{s.key}">{escape(s.label)}</option>' for s in PRECEDENCE)
    what = "fleet results, read-only" if settings.get("source") == "fleet" else "store"
    body = (
        f'<h1>Fleet <small id="store-name">{escape(settings["store"])}</small>'
        f'<small id="source">({what})</small></h1>'
        '<div class="toolbar">'
        '<label>Filter <input id="filter" type="search" placeholder="valve name"></label>'
        f'<label>Status <select id="status-filter"><option value="">all</option>{options}'
        "</select></label>"
        '<label>Sort <select id="sort"><option value="status">status (worst first)</option>'
        '<option value="name">name</option><option value="score">score / threshold</option>'
        '<option value="age">time since last window</option></select></label>'
        '<span id="counts"></span></div>'
        f"{_legend()}"
        '<p id="message" class="message" hidden></p>'
        '<div id="tiles" class="tiles" aria-live="polite"></div>'
    )
    return _layout("Fleet", body, page="fleet", data=_common(settings), scripts=["fleet.js"])


def _journal_rows(journal: list[dict[str, Any]]) -> str:
    if not journal:
        return f'<tr><td colspan="{len(JOURNAL_COLUMNS)}">no alarm history</td></tr>'
    return "".join(
        "<tr>"
        + "".join(f"<td>{escape(str(j.get(k) or ''))}</td>" for k in JOURNAL_COLUMNS)
        + "</tr>"
        for j in journal
    )


def _actions(read_only: bool) -> str:
    if read_only:
        return '<p class="note">read-only dashboard: alarm actions are off</p>'
    buttons = "".join(
        f'<button type="button" data-action="{a}" title="{escape(ACTIONS[a])}">{label}</button>'
        for a, label in (("ack", "Acknowledge"), ("unshelve", "Unshelve"))
    )
    shelve = (
        '<label>for <select id="shelve-for"><option>1h</option><option>8h</option>'
        "<option>1d</option></select></label>"
        f'<button type="button" data-action="shelve" title="{escape(ACTIONS["shelve"])}">'
        "Shelve</button>"
    )
    return f'<div class="actions">{buttons}{shelve}<span class="action-result"></span></div>'


def _fact_rows(d: Mapping[str, Any], prefix: str = "") -> str:
    out = []
    for k, val in d.items():
        if isinstance(val, Mapping):
            out.append(_fact_rows(val, f"{prefix}{k}."))
        elif isinstance(val, list) and val and all(isinstance(x, Mapping) for x in val):
            for i, x in enumerate(val):
                out.append(_fact_rows(x, f"{prefix}{k}[{i}]."))
        else:
            text = ", ".join(map(str, val)) if isinstance(val, list) else str(val)
            out.append(f"<tr><th>{escape(prefix + k)}</th><td>{escape(text)}</td></tr>")
    return "".join(out)


def _model_section(model: Mapping[str, Any] | None) -> str:
    if model is None:
        return (
            '<h2>Model</h2><p class="note">Serve with --config MONITOR.toml to show the'
            " model of each valve (training records, orders, fit, detector).</p>"
        )
    return f'<h2>Model</h2><table class="facts model">{_fact_rows(model)}</table>'


def last_fault_text(f: Mapping[str, Any] | None) -> str:
    """The newest faulty window and its diagnosis in words (plain text, to be escaped)."""
    if f is None:
        return "No faulty window in the store."
    end = str(f["end_time"] or "")[:19].replace("T", " ")
    diag = f["diagnosis"] or "not diagnosed (a window judged before diagnosis existed)"
    return f"Latest faulty window (ending {end} UTC): {diag}"


def valve_page(settings: Mapping[str, Any], v: Mapping[str, Any]) -> str:
    """One valve: status, trends of score and residual (zoomable), alarm history."""
    name = escape(v["valve"])
    reasons = "; ".join(v["reasons"])
    spans = "".join(f'<button type="button" data-span="{s}">{s}</button>' for s in (*SPANS, "all"))
    cfg = v["alarm_config"]
    facts = "".join(
        f"<tr><th>{escape(k)}</th><td>{escape(str(cfg[k]))}</td></tr>" for k in sorted(cfg)
    )
    body = (
        f'<h1>Valve <span id="valve-name">{name}</span> '
        f'<span id="valve-status" class="badge st-{escape(v["status"])}">'
        f'<span class="sym">{SYMBOLS[v["status"]]}</span>{escape(v["status_label"])}</span></h1>'
        f'<p class="reasons">{escape(reasons)}</p>'
        f'<p>Alarm: <strong id="alarm-state">{escape(v["alarm"]["state"])}</strong> · '
        f'priority <strong id="alarm-priority">{escape(str(v.get("priority", "")))}</strong> · '
        f"{int(v['windows'])} windows judged · last sample "
        f"{escape(str(v['last_sample_time'] or 'none'))}</p>"
        f'<p id="last-fault" class="diagnosis">{escape(last_fault_text(v.get("last_fault")))}</p>'
        f"{_actions(settings['read_only'])}"
        f'<div class="toolbar spans">Span {spans}<span id="span-label"></span></div>'
        '<p class="note">Drag across a chart to zoom in; double-click to go back to the span.'
        " Long spans are reduced on the server to the least and greatest value per pixel"
        " column.</p>"
        '<h2>Window score against its threshold</h2><div class="chart" id="chart-score">'
        '<canvas></canvas><div class="readout"></div></div>'
        '<h2>Residual rms, % of stroke</h2><div class="chart" id="chart-rms">'
        '<canvas></canvas><div class="readout"></div></div>'
        "<h2>Measured and predicted position (the position's units)</h2>"
        '<div class="chart" id="chart-position">'
        '<canvas></canvas><div class="readout"></div></div>'
        "<h2>Residual: measured minus predicted position (the position's units)</h2>"
        '<div class="chart"'
        ' id="chart-residual"><canvas></canvas><div class="readout"></div></div>'
        '<p class="note" id="trace-note"></p>'
        '<h2>Alarm history</h2><table class="journal"><thead><tr><th>time (UTC)</th>'
        "<th>event</th><th>from</th><th>to</th><th>cause</th><th>by</th><th>diagnosis</th>"
        "</tr></thead>"
        f"<tbody>{_journal_rows(v['journal'])}</tbody></table>"
        f"{_model_section(v.get('model'))}"
        f'<h2>Alarm configuration</h2><table class="facts">{facts}</table>'
    )
    data = {**_common(settings), "valve": v["valve"]}
    return _layout(
        f"Valve {v['valve']}", body, page="valve", data=data, scripts=["chart.js", "valve.js"]
    )


def alarms_page(settings: Mapping[str, Any]) -> str:
    """The ISA-18.2 alarm list with acknowledge and shelve buttons."""
    body = (
        "<h1>Alarms</h1>"
        '<div class="toolbar"><label><input type="checkbox" id="show-normal"> show valves in'
        " the normal state</label>"
        '<label>shelve for <select id="shelve-for"><option>1h</option><option>8h</option>'
        '<option>1d</option></select></label><span id="counts"></span></div>'
        '<p id="message" class="message" hidden></p>'
        '<table class="alarms"><thead><tr><th>state</th><th>since (UTC)</th><th>valve</th>'
        "<th>priority</th><th>NE 107</th><th>cause</th><th>actions</th></tr></thead>"
        '<tbody id="alarm-rows"></tbody></table>'
    )
    return _layout("Alarms", body, page="alarms", data=_common(settings), scripts=["alarms.js"])


def error_page(status: int, title: str, message: str) -> str:
    """A plain page for a bad request or a missing page; ``message`` is escaped."""
    body = (
        f'<h1 class="error-title">{status} {escape(title)}</h1>'
        f'<p class="error-message">{escape(message)}</p>'
        '<p><a href="/">Back to the fleet</a></p>'
    )
    return _layout(title, body, page="error", data={})
