"""The plant report as one self-contained HTML file: the heat map and a table of valves.

The file needs nothing else: the heat map is embedded as a PNG ``data:`` URI, the style
and the few lines of script that sort the table by a clicked column are inline, and
nothing is fetched from anywhere. Every text taken from the results (valve names,
failure reasons, statuses) is HTML-escaped.
"""

from __future__ import annotations

import base64
import html
import math
import os
from pathlib import Path
from typing import Any

import pandas as pd

from .._atomic import atomic_path
from ..ne107 import NE107
from ._report import diagnosis_label, plant_order, plant_png, read_plant

__all__ = ["NE107_COLOURS", "plant_html", "write_plant_html"]

#: The NE 107 symbols' colours by status label: (background, text).
NE107_COLOURS = {
    NE107.NORMAL.label: ("#2e7d32", "#ffffff"),
    NE107.FAILURE.label: ("#c62828", "#ffffff"),
    NE107.CHECK_FUNCTION.label: ("#ef6c00", "#000000"),
    NE107.OFF_SPEC.label: ("#fdd835", "#000000"),
    NE107.MAINTENANCE_REQUIRED.label: ("#1565c0", "#ffffff"),
}

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.3em; } p.note { color: #555; max-width: 60em; }
img { max-width: 100%; border: 1px solid #ccc; }
table { border-collapse: collapse; margin-top: 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; cursor: pointer; user-select: none; }
td.text, th.text { text-align: left; }
th[aria-sort=ascending]::after { content: " \\25B2"; }
th[aria-sort=descending]::after { content: " \\25BC"; }
span.ne107 { display: inline-block; padding: 0 0.5em; border-radius: 0.3em; white-space: nowrap; }
tr.failed td { color: #888; }
"""

# Sorts the table by the clicked column: numbers by value (empty last), text by name.
_SCRIPT = """
document.querySelectorAll("table.valves th").forEach(function (th, col) {
  th.addEventListener("click", function () {
    var table = th.closest("table"), body = table.tBodies[0];
    var up = th.getAttribute("aria-sort") !== "ascending";
    table.querySelectorAll("th").forEach(function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", up ? "ascending" : "descending");
    var key = function (row) {
      var cell = row.cells[col];
      return cell ? cell.getAttribute("data-sort") : "";
    };
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = key(a), y = key(b);
      if (x === y) { return 0; }
      if (x === "") { return 1; }
      if (y === "") { return -1; }
      var nx = Number(x), ny = Number(y);
      var c = (isNaN(nx) || isNaN(ny)) ? (x < y ? -1 : 1) : nx - ny;
      return up ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  });
});
"""

#: The table's columns: heading, and whether it holds text (left-aligned).
_COLUMNS = (
    ("rank", False),
    ("valve", True),
    ("windows", False),
    ("faulty %", False),
    ("first faulty window", True),
    ("alarm", True),
    ("fault began (estimate)", True),
    ("diagnosis", True),
    ("score trend, thresholds / day", False),
    ("largest score / threshold", False),
    ("NE 107 status", True),
)


def _missing(x: Any) -> bool:
    return x is None or (not isinstance(x, str) and bool(pd.isna(x)))


def _cell(text: str, sort: Any, *, left: bool = False) -> str:
    key = "" if _missing(sort) else str(sort)
    cls = ' class="text"' if left else ""
    return f'<td{cls} data-sort="{html.escape(key)}">{text}</td>'


def _when(stamp: Any, seconds: Any) -> str:
    """A time as the results give it: the date-time if the record had one, else seconds."""
    if not _missing(stamp):
        return html.escape(pd.Timestamp(stamp).strftime("%Y-%m-%d %H:%M:%S"))
    return "-" if _missing(seconds) else f"{float(seconds):.0f} s"


def _number(x: Any, spec: str, scale: float = 1.0) -> str:
    return "-" if _missing(x) or not math.isfinite(float(x)) else format(scale * float(x), spec)


def _status(name: Any, code: Any) -> str:
    text = str(name)
    back, fore = NE107_COLOURS.get(text, ("#9e9e9e", "#000000"))
    shown = f"{html.escape(text)} ({int(code)})" if not _missing(code) else html.escape(text)
    return f'<span class="ne107" style="background:{back};color:{fore}">{shown}</span>'


def _field(r: Any, key: str) -> Any:
    """A summary field; None for results written before the field existed."""
    return getattr(r, key, None)


def _diagnosis_cell(r: Any) -> str:
    """The diagnosis in a few words, the whole sentence as its tooltip."""
    label = diagnosis_label(r)
    if label is None:
        return _cell("-", None, left=True)
    note = _field(r, "diagnosis_note")
    tip = "" if _missing(note) else f' title="{html.escape(str(note))}"'
    return f'<td class="text"{tip} data-sort="{html.escape(label)}">{html.escape(label)}</td>'


def _row(rank: int | None, r: Any) -> str:
    if r.state != "done":
        reason = html.escape(str(r.reason)) if not _missing(r.reason) else "unknown reason"
        return (
            f'<tr class="failed">{_cell("-", None)}'
            f"{_cell(html.escape(str(r.valve)), r.valve, left=True)}"
            f'<td class="text" colspan="{len(_COLUMNS) - 2}" data-sort="">'
            f"failed: {reason}</td></tr>"
        )
    onset = _field(r, "diagnosis_onset_time_s")
    cells = [
        _cell(str(rank), rank),
        _cell(html.escape(str(r.valve)), r.valve, left=True),
        _cell(_number(r.windows, ".0f"), r.windows),
        _cell(_number(r.faulty_fraction, ".1f", 100.0), r.faulty_fraction),
        _cell(_when(r.first_fault_time, r.first_fault_time_s), r.first_fault_time_s, left=True),
        _cell(_when(r.alarm_time, r.alarm_time_s), r.alarm_time_s, left=True),
        _cell(_when(_field(r, "diagnosis_onset_time"), onset), onset, left=True),
        _diagnosis_cell(r),
        _cell(_number(r.ratio_trend_per_day, "+.3g"), r.ratio_trend_per_day),
        _cell(_number(r.max_ratio, ".3g"), r.max_ratio),
        _cell(_status(r.status, r.status_code), r.status_code, left=True),
    ]
    return "<tr>" + "".join(cells) + "</tr>"


def _head(columns: tuple[tuple[str, bool], ...]) -> str:
    """A table's heading cells: ``(name, left-aligned)`` each, sorted by ``rank`` first."""
    return "".join(
        f"<th{' class=text' if left else ''}{' aria-sort=ascending' if name == 'rank' else ''}>"
        f"{html.escape(name)}</th>"
        for name, left in columns
    )


def plant_html(
    summary: pd.DataFrame, png: bytes, *, title: str = "valvewatch plant report", extra: str = ""
) -> str:
    """The report page for a ``fleet detect`` summary and its heat map.

    Parameters
    ----------
    summary : DataFrame
        ``summary.parquet`` of ``fleet detect`` (:data:`valvewatch.fleet.SUMMARY_COLUMNS`).
    png : bytes
        The heat map (:func:`plant_png`), embedded as a ``data:`` URI.
    title : str
        The page's title and heading.
    extra : str
        HTML placed after the valves' table (the loops' section of
        :func:`valvewatch.fleet.loop_section`).

    Returns
    -------
    str
        The whole HTML document. The table lists the scored valves in the heat map's
        order (earliest alarm first, then the largest excess), then the valves that
        failed with their reasons; a click on a heading sorts by that column.
    """
    order = plant_order(summary)
    failed = summary[summary["state"] != "done"].sort_values("valve")
    rows = [_row(i + 1, r) for i, r in enumerate(order.itertuples(index=False))]
    rows += [_row(None, r) for r in failed.itertuples(index=False)]
    head = _head(_COLUMNS)
    n_alarm = int((order["status"] != NE107.NORMAL.label).sum())
    worst = html.escape(str(order["valve"].iloc[0])) if len(order) else "-"
    image = base64.b64encode(png).decode("ascii")
    t = html.escape(title)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{t}</title>
<style>{_STYLE}</style>
</head>
<body>
<h1>{t}</h1>
<p class="note">{len(summary)} valves, {len(order)} scored, {len(failed)} failed;
{n_alarm} not Good (NE 107). Worst: {worst}.</p>
<img alt="valves x time heat map of score / threshold" src="data:image/png;base64,{image}">
<p class="note">Colour: the largest score / threshold of a valve's windows in each time bin
(1 = the threshold; log scale); a black tick marks the alarm, the first block of windows
that the NE 107 rule flags. "Fault began" is the onset the diagnosis fits to the data of the
first faulty windows; the diagnosis gives the fault's size at the last faulty windows (the
whole sentence when the pointer rests on it). Click a heading to sort the table by that column.</p>
<table class="valves">
<thead><tr>{head}</tr></thead>
<tbody>
{chr(10).join(rows)}
</tbody>
</table>
<script>{_SCRIPT}</script>
{extra}</body>
</html>
"""


def write_plant_html(
    results: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    bins: int = 200,
    extra: str = "",
) -> list[str]:
    """Write the report of ``fleet detect`` results as one HTML file, atomically.

    Returns the scored valves in the heat map's order (worst first). See
    :func:`plant_html` (``extra``: HTML after the valves' table) and
    :func:`valvewatch.fleet.plot_plant`.
    """
    summary, order, frames = read_plant(results)
    page = plant_html(summary, plant_png(order, frames, bins=bins), extra=extra)
    with atomic_path(out) as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    return order["valve"].tolist()
