"""The plant report of loops: loops ranked by stiction probability, as a picture and a table.

:func:`plot_loops` draws the loops of ``fleet loop-check`` results ranked by their
stiction probability, each bar coloured by its verdict (the loops' analog of the valve
heat map); :func:`loop_section` is their part of the HTML report, a table sortable as
the valves' is. :func:`write_report` writes what ``valvewatch fleet report`` writes for
a results folder: the valves', the loops' or both.
"""

from __future__ import annotations

import base64
import html
import io
import json
import os
from pathlib import Path
from typing import Any

import pandas as pd

from .._atomic import atomic_path
from .._errors import DataError
from ._html import _SCRIPT, _STYLE, _cell, _head, _missing, _number
from ._layout import LOOPS_FILE, SUMMARY_FILE, is_fleet_results, is_loop_results, loops_path

__all__ = ["VERDICT_COLOURS", "loop_order", "loop_png", "loop_section", "plot_loops",
           "read_loops", "write_report"]  # fmt: skip

#: Each stiction verdict's colour in the picture and the table: (background, text).
VERDICT_COLOURS = {
    "stiction": ("#c62828", "#ffffff"),
    "no stiction": ("#2e7d32", "#ffffff"),
    "cannot tell": ("#9e9e9e", "#000000"),
}
#: The most loops the picture names, one bar each (the rest are counted in its title).
MAX_BARS = 80


def read_loops(results: str | os.PathLike[str]) -> pd.DataFrame:
    """``loops.parquet`` of ``fleet loop-check`` results."""
    p = loops_path(results)
    if not p.is_file():
        raise DataError(f"{results}: no {LOOPS_FILE}; run 'valvewatch fleet loop-check' first")
    return pd.read_parquet(p)


def loop_order(loops: pd.DataFrame) -> pd.DataFrame:
    """The checked loops, the most probably sticking first (then by name)."""
    s = loops[loops["state"] == "done"].copy()
    s["_p"] = -s["probability"].fillna(0.5)
    return s.sort_values(["_p", "loop"]).drop(columns=["_p"])


def _label(r: Any) -> str:
    size = "" if _missing(r.size_pct) else f": S {float(r.size_pct):.2g} %"
    return f"{r.loop}{size}"


def loop_png(order: pd.DataFrame) -> bytes:
    """The loops of ``order`` (at most :data:`MAX_BARS`, the first) as bars of their
    stiction probability, coloured by verdict, as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    shown = order.head(MAX_BARS)
    n = len(shown)
    colours = [VERDICT_COLOURS.get(str(v), ("#9e9e9e", ""))[0] for v in shown["stiction"]]
    fig, ax = plt.subplots(figsize=(8, max(2.5, 0.2 * n + 1.5)))
    ax.barh(range(n), shown["probability"].fillna(0.5).to_numpy(float), color=colours)
    ax.set_yticks(range(n), [_label(r) for r in shown.itertuples(index=False)], fontsize=7)
    ax.axvline(0.5, color="k", lw=0.8, ls="--")
    ax.set_xlim(0, 1)
    ax.invert_yaxis()
    ax.set_xlabel("stiction probability (above 0.5: stiction)")
    more = f" (the first {n} of {len(order)})" if len(order) > n else ""
    ax.set_title(f"loops ranked by stiction probability{more}")
    ax.legend(handles=[Patch(color=c, label=v) for v, (c, _) in VERDICT_COLOURS.items()],
              loc="lower right", fontsize=7, framealpha=0.8)  # fmt: skip
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def plot_loops(results: str | os.PathLike[str], out: str | os.PathLike[str]) -> list[str]:
    """Draw the loops of ``fleet loop-check`` results ranked by stiction probability into
    a PNG, atomically; return the checked loops in that order."""
    order = loop_order(read_loops(results))
    if order.empty:
        raise DataError(f"{results}: no loop was checked")
    png = loop_png(order)
    with atomic_path(out) as tmp:
        Path(tmp).write_bytes(png)
    return order["loop"].tolist()


#: The loop table's columns: heading, and whether it holds text (left-aligned).
_COLUMNS = (
    ("rank", False), ("loop", True), ("type", True), ("samples", False),
    ("stiction", True), ("probability", False), ("S, % of span", False),
    ("S interval", True), ("J, % of span", False), ("oscillation period, s", False),
    ("regularity", False), ("shared with", True), ("travel, %", False),
    ("reversals", False), ("at the limits, s", False), ("in manual, s", False),
)  # fmt: skip


def _verdict_cell(r: Any) -> str:
    verdict = str(r.stiction)
    back, fore = VERDICT_COLOURS.get(verdict, ("#9e9e9e", "#000000"))
    methods = json.loads(r.methods) if not _missing(r.methods) else []
    tip = "; ".join([str(r.stiction_reason)] + [f"{m['name']}: {m['verdict']}" for m in methods])
    return (f'<td class="text" title="{html.escape(tip)}" data-sort="{html.escape(verdict)}">'
            f'<span class="ne107" style="background:{back};color:{fore}">'
            f"{html.escape(verdict)}</span></td>")  # fmt: skip


def _loop_row(rank: int | None, r: Any) -> str:
    name = _cell(html.escape(str(r.loop)), r.loop, left=True)
    if r.state != "done":
        reason = html.escape(str(r.reason)) if not _missing(r.reason) else "unknown reason"
        span = len(_COLUMNS) - 2
        return (f'<tr class="failed">{_cell("-", None)}{name}<td class="text" '
                f'colspan="{span}" data-sort="">failed: {reason}</td></tr>')  # fmt: skip
    interval = "-"
    if not _missing(r.size_low_pct):
        interval = f"{float(r.size_low_pct):.2f}..{float(r.size_high_pct):.2f}"
    kind = "-" if _missing(r.loop_type) else html.escape(str(r.loop_type))
    period = r.period_s if bool(r.oscillation) else None
    shared = "-" if _missing(r.shared_with) or not r.shared_with else str(r.shared_with)
    cells = [
        _cell(str(rank), rank), name, _cell(kind, r.loop_type, left=True),
        _cell(_number(r.samples, ".0f"), r.samples), _verdict_cell(r),
        _cell(_number(r.probability, ".2f"), r.probability),
        _cell(_number(r.size_pct, ".2f"), r.size_pct),
        _cell(interval, r.size_low_pct, left=True),
        _cell(_number(r.slip_jump_pct, ".2f"), r.slip_jump_pct),
        _cell(_number(period, ".0f"), period), _cell(_number(r.regularity, ".2f"), r.regularity),
        _cell(html.escape(shared), shared if shared != "-" else None, left=True),
        _cell(_number(r.travel_pct, ".1f"), r.travel_pct), _cell(str(r.reversals), r.reversals),
        _cell(_number(r.time_at_limits_s, "g"), r.time_at_limits_s),
        _cell(_number(r.time_in_manual_s, "g"), r.time_in_manual_s),
    ]  # fmt: skip
    return "<tr>" + "".join(cells) + "</tr>"


def loop_section(loops: pd.DataFrame, png: bytes) -> str:
    """The loops' part of the report page: a heading, the picture, and the table (the
    checked loops in the picture's order, then those that failed with their reasons;
    a click on a heading sorts by that column)."""
    order = loop_order(loops)
    failed = loops[loops["state"] != "done"].sort_values("loop")
    rows = [_loop_row(i + 1, r) for i, r in enumerate(order.itertuples(index=False))]
    rows += [_loop_row(None, r) for r in failed.itertuples(index=False)]
    head = _head(_COLUMNS)
    n_st = int((order["stiction"] == "stiction").sum())
    n_osc = int(order["oscillation"].fillna(False).sum())
    image = base64.b64encode(png).decode("ascii")
    script = _SCRIPT.replace("table.valves", "table.loops")
    return f"""<h2>Control loops</h2>
<p class="note">{len(loops)} loops, {len(order)} checked, {len(failed)} failed;
{n_st} with stiction, {n_osc} oscillating regularly.</p>
<img alt="loops ranked by stiction probability" src="data:image/png;base64,{image}">
<p class="note">Loops ranked by the probability that their valve sticks, coloured by the
verdict; S and J are the stiction's size and slip jump (% of the valve's span, with the
interval of S) when the verdict is stiction. Each method's verdict shows when the pointer
rests on the verdict. Click a heading to sort the table by that column.</p>
<table class="loops">
<thead><tr>{head}</tr></thead>
<tbody>
{chr(10).join(rows)}
</tbody>
</table>
<script>{script}</script>
"""


def _loops_page(section: str, title: str) -> str:
    t = html.escape(title)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{t}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n"
            f"{section}</body>\n</html>\n")  # fmt: skip


def write_report(
    results: str | os.PathLike[str], out: str | os.PathLike[str]
) -> tuple[list[str], list[str]]:
    """Write the plant report of a results folder: an HTML page if ``out`` ends in
    ``.html`` / ``.htm`` (the valves' heat map and table, the loops' picture and table:
    whichever the folder holds), else a PNG (the valves' heat map; the loops' picture
    when the folder holds loops only). Returns the valves and the loops, worst first
    (empty for what the folder does not hold, or the PNG does not show)."""
    from ._html import write_plant_html
    from ._report import plot_plant

    valves, loops = is_fleet_results(results), is_loop_results(results)
    if not valves and not loops:
        raise DataError(
            f"{results}: no {SUMMARY_FILE} or {LOOPS_FILE}; run 'valvewatch fleet detect' "
            "or 'valvewatch fleet loop-check' first"
        )
    page = str(out).lower().endswith((".html", ".htm"))
    if not page:
        return (plot_plant(results, out), []) if valves else ([], plot_loops(results, out))
    frame = read_loops(results) if loops else None
    order = [] if frame is None else loop_order(frame)["loop"].tolist()
    section = "" if frame is None else loop_section(frame, loop_png(loop_order(frame)))
    if valves:
        return write_plant_html(results, out, extra=section), order
    with atomic_path(out) as tmp:
        Path(tmp).write_text(_loops_page(section, "valvewatch plant report"), encoding="utf-8")
    return [], order
