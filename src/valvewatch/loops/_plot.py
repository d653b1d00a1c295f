"""The loop-check figure: OP, PV and SP over time; the OP-PV plot with the fitted valve.

Matplotlib is imported only here, when a figure is drawn (the Agg renderer, no display).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._atomic import atomic_path
from ._check import LoopCheck

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_loop_check"]

OP_COLOR, PV_COLOR, SP_COLOR, FIT_COLOR = "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e"


def _title(check: LoopCheck) -> str:
    v = check.verdict
    text = f"{check.name}: {v.verdict} (probability {v.probability:.2f})"
    if check.size_pct is not None:
        text += f", S {check.size_pct:.2f} %, J {check.slip_jump_pct:.2f} % of span"
    osc = check.oscillation
    if osc.present and osc.period_s:
        text += f"; oscillating, period {osc.period_s:.0f} s"
    return text


def _trend(ax: Axes, check: LoopCheck) -> None:
    rec = check.record
    assert rec.time_s is not None and rec.auto is not None
    t = rec.time_s / 60.0
    ax.plot(t, rec.op, color=OP_COLOR, lw=0.8, label="OP")
    ax.set_xlabel("time, min")
    ax.set_ylabel("OP, %" if rec.op_in_span else "OP")
    right = ax.twinx()
    right.plot(t, rec.pv, color=PV_COLOR, lw=0.8, label="PV")
    if rec.sp is not None:
        right.plot(t, rec.sp, color=SP_COLOR, lw=0.8, label="SP")
    right.set_ylabel(f"PV, SP{', ' + rec.pv_unit if rec.pv_unit else ''}")
    manual = ~rec.auto
    if manual.any():
        ax.fill_between(t, 0, 1, where=manual, transform=ax.get_xaxis_transform(),
                        color="0.85", label="manual")  # fmt: skip
    if check.signals is not None:
        a, b = check.signals.start, check.signals.stop - 1
        ax.axvspan(t[a], t[b], color="#ffe9b0", alpha=0.35, lw=0, label="judged")
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="upper right", fontsize=8)


def _op_pv(ax: Axes, check: LoopCheck) -> None:
    s = check.signals
    rec = check.record
    if s is None:
        ax.plot(rec.op, rec.pv, ".", ms=2, color="0.5")
    else:
        ax.plot(s.op, s.pv, "-", lw=0.3, color="0.7")
        ax.plot(s.op, s.pv, ".", ms=2, color="0.4", label="record")
        fit = check.fit
        if fit is not None and not s.integrating:
            ax.plot(s.op, fit.target_fit, "-", lw=0.8, color=FIT_COLOR, label="sticking-valve fit")
        ax.legend(fontsize=8)
    ax.set_xlabel("OP, %" if rec.op_in_span else "OP")
    ax.set_ylabel("PV")
    ax.set_title("OP-PV plot", fontsize=9)


def _valve(ax: Axes, check: LoopCheck) -> None:
    s, fit = check.signals, check.fit
    ax.set_title("fitted valve: position against OP", fontsize=9)
    ax.set_xlabel("OP, %")
    ax.set_ylabel("valve position, %")
    if s is None or fit is None:
        ax.text(0.5, 0.5, "no fit", ha="center", va="center", transform=ax.transAxes)
        return
    op = s.op[: fit.position_pct.size]
    lo, hi = float(np.min(op)), float(np.max(op))
    ax.plot([lo, hi], [lo, hi], ":", color="0.6", lw=0.8, label="linear valve")
    ax.plot(op, fit.position_pct, "-", color=FIT_COLOR, lw=0.9,
            label=f"S {fit.size_pct:.2f} %, J {fit.slip_jump_pct:.2f} %")  # fmt: skip
    ax.legend(fontsize=8)


def plot_loop_check(check: LoopCheck, path: str | os.PathLike[str]) -> Path:
    """Draw ``check``'s figure and write it (PNG, or the format of the suffix) atomically."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 8), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=(1.0, 1.2))
    _trend(fig.add_subplot(grid[0, :]), check)
    _op_pv(fig.add_subplot(grid[1, 0]), check)
    _valve(fig.add_subplot(grid[1, 1]), check)
    fig.suptitle(_title(check), fontsize=10)
    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or "png"
    with atomic_path(p) as tmp:
        fig.savefig(tmp, dpi=120, format=fmt)
    return p
