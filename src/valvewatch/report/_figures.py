"""Report figures: the paper's Fig. 3 and Fig. 5, residual traces, ROC curves.

Every function takes a result object (computing is kept apart from plotting), draws on a
:class:`matplotlib.figure.Figure` (no pyplot, no display: the Agg renderer) and writes a
PNG. Positions are shown in % of stroke, pressures in kPa, time in s (a dated record's
trace: dates and times, UTC).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from .._atomic import atomic_path
from ..detection import DetectionResult
from ..diagnosis import Diagnosis
from ..evaluation import Fig3Data, Fig5Data, RocCurve

__all__ = ["plot_fig3", "plot_fig5", "plot_residual_trace", "plot_roc", "residual_trace_figure"]

NORMAL = "#1f77b4"
FAULTY = "#d62728"
PRED = "#ff7f0e"
FITTED = "#2ca02c"
_DPI = 150


def _save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write the PNG atomically: a temporary file in the same folder, then a rename."""
    p = Path(path)
    with atomic_path(p) as tmp:
        fig.savefig(tmp, dpi=_DPI, format="png")
    return p


_XLABEL = {
    "input": "input energy $E_u = \\sum u^2$\n(u: input, 0..1 of 20..100 kPa)",
    "output": "output energy $E_y = \\sum y^2$\n(y: stem position, fraction of stroke)",
}
_RLABEL = "residual energy $E_r = \\sum (y - \\hat{y})^2$"


def plot_fig3(data: Fig3Data, path: str | os.PathLike[str]) -> Path:
    """The paper's Fig. 3: energies of random signals, normal valve vs faulty valve.

    A 3-D scatter of ``(E_u, E_y, E_r)`` and, because a 3-D view hides depth on paper,
    the two projections on the residual energy (log scale).
    """
    fig = Figure(figsize=(14, 5.4), layout="constrained")
    fig.get_layout_engine().set(w_pad=0.3, h_pad=0.05)  # type: ignore[union-attr, call-arg]
    gs = fig.add_gridspec(1, 3, width_ratios=[1.3, 1, 1])
    n, f = data.normal, data.faulty
    normal_lbl = f"normal valve ({len(n)} signals)"
    faulty_lbl = f"{data.label} ({len(f)} signals)"
    ax3 = fig.add_subplot(gs[0], projection="3d")
    floor = 1e-5
    for e, c, m, lbl in ((n, NORMAL, "o", normal_lbl), (f, FAULTY, "*", faulty_lbl)):
        ax3.scatter(
            e.input,
            e.output,
            np.log10(np.maximum(e.residual, floor)),
            c=c,
            marker=m,
            s=28 if m == "o" else 60,
            label=lbl,
            depthshade=False,
            edgecolors="k" if m == "o" else "none",
            linewidths=0.3,
        )
    ax3.set_xlabel("$E_u$ (input)")
    ax3.set_ylabel("$E_y$ (output)")
    ax3.set_title("energies of each 160-sample signal")
    ax3.view_init(elev=18, azim=-60)
    ax3.set_zlabel("$\\log_{10} E_r$ (residual)", labelpad=10)
    for ax, attr, sym in (
        (fig.add_subplot(gs[1]), "input", "E_u"),
        (fig.add_subplot(gs[2]), "output", "E_y"),
    ):
        ax.scatter(
            getattr(n, attr),
            n.residual,
            c=NORMAL,
            marker="o",
            s=26,
            label=normal_lbl,
            edgecolors="k",
            linewidths=0.3,
        )
        ax.scatter(getattr(f, attr), f.residual, c=FAULTY, marker="*", s=60, label=faulty_lbl)
        ax.set_yscale("log")
        ax.set_xlabel(_XLABEL[attr])
        ax.set_ylabel(_RLABEL)
        ax.grid(True, which="major", alpha=0.3)
        ax.set_title(f"residual energy against ${sym}$")
    fig.axes[1].legend(loc="center left", fontsize=9, framealpha=0.9)
    fig.suptitle(
        f"Signal energies of {len(n) + len(f)} random band-limited signals: normal valve "
        f"vs {data.label} (seed {data.seed})",
        fontsize=12,
    )
    fig.supxlabel(
        "Energies are sums of squares of the normalised signals over each 160-sample signal "
        "(16 s at 0.1 s); the residual is the measured minus the free-run predicted position.",
        fontsize=8.5,
        color="0.3",
    )
    return _save(fig, path)


def plot_fig5(
    data: Fig5Data,
    path: str | os.PathLike[str],
    *,
    model_label: str = "neural network output (free run)",
) -> Path:
    """The paper's Fig. 5: free-run prediction against the valve output on validation data."""
    fig = Figure(figsize=(11, 6.2), layout="constrained")
    ax, axr = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    t = data.time_s
    ax.plot(
        t,
        100 * data.u,
        color="0.7",
        lw=1.0,
        drawstyle="steps-post",
        label="demanded position (input)",
    )
    ax.plot(t, 100 * data.y, color="k", lw=1.6, ls=":", label="valve output (measured)")
    ax.plot(t, 100 * data.prediction, color=PRED, lw=1.3, label=model_label)
    ax.set_ylabel("stem position (% of stroke)")
    ax.set_ylim(-3, 116)
    ax.set_yticks(range(0, 101, 20))
    ax.legend(loc="upper center", fontsize=9, ncols=3, framealpha=0.95)
    ax.grid(True, alpha=0.3)
    p = data.params
    ax.set_title(
        f"valve Ts {p.stroke_time_s:g} s, Tc {p.time_constant_s:g} s, friction "
        f"{100 * p.friction:g} %; band-limited random input (seed {data.seed}); "
        f"free-run NRMSE {data.nrmse:.4f}, fit {data.fit_percent:.1f} %",
        fontsize=10,
    )
    axr.plot(t, 100 * (data.y - data.prediction), color=FAULTY, lw=0.9)
    axr.axhline(0, color="k", lw=0.6)
    axr.set_ylabel("residual\n(% of stroke)")
    axr.set_xlabel("time (s)")
    axr.grid(True, alpha=0.3)
    fig.suptitle("Prediction of the healthy valve on random validation data", fontsize=12)
    return _save(fig, path)


def plot_residual_trace(
    result: DetectionResult,
    y: NDArray[np.float64],
    path: str | os.PathLike[str],
    *,
    dt: float = 0.1,
    t0: float = 0.0,
    title: str = "",
    fault_start_s: float | None = None,
    diagnosis: Diagnosis | None = None,
) -> Path:
    """Measured and predicted position, residual, and the window statistic against its threshold.

    The time axis (s) is the result's :class:`~valvewatch.detection.TimeAxis` when it has
    one (``detect`` gives it; the time then jumps over gaps), else ``t0 + k dt``;
    ``fault_start_s`` is on the same axis. A record with date-time stamps is drawn
    against dates and times (UTC). The legends stand above their panels, never over
    the data. With a ``diagnosis`` of the same record, the
    top hypothesis's fitted model (:attr:`Hypothesis.prediction`) is drawn beside the
    measurement over the samples it was fitted to.
    """
    fig = residual_trace_figure(
        result, y, dt=dt, t0=t0, title=title, fault_start_s=fault_start_s, diagnosis=diagnosis
    )
    return _save(fig, path)


def residual_trace_figure(
    result: DetectionResult,
    y: NDArray[np.float64],
    *,
    dt: float = 0.1,
    t0: float = 0.0,
    title: str = "",
    fault_start_s: float | None = None,
    diagnosis: Diagnosis | None = None,
) -> Figure:
    """The figure of :func:`plot_residual_trace`, not yet written.

    The time axis (s) is the result's :class:`~valvewatch.detection.TimeAxis` when it has
    one (``detect`` gives it; the time then jumps over gaps), else ``t0 + k dt``;
    ``fault_start_s`` is on the same axis. With a ``diagnosis`` of the same record, the
    top hypothesis's fitted model (:attr:`Hypothesis.prediction`) is drawn beside the
    measurement over the samples it was fitted to.
    """
    fig = Figure(figsize=(11, 7), layout="constrained")
    ax, axr, axe = fig.subplots(3, 1, sharex=True, height_ratios=[2, 1, 1.3])
    # the result's own time axis when it has one (it jumps over gaps), else t0 + k dt
    t = result.time.time_s if result.time is not None else t0 + np.arange(y.size) * dt
    dt = result.time.dt if result.time is not None else dt
    t, dt, fault_start_s, xlabel = _x_axis(result, np.asarray(t, np.float64), dt, fault_start_s)
    # a NaN after the last sample before each gap, so that no line is drawn across it
    cut = np.flatnonzero(np.diff(t) > 1.5 * dt) + 1
    tp, yp, pp, rp = (np.insert(np.asarray(a, dtype=float), cut, np.nan)
                      for a in (t, y, result.prediction, result.residual))  # fmt: skip
    ax.plot(tp, 100 * yp, color="k", lw=1.0, label="measured position")
    ax.plot(tp, 100 * pp, color=PRED, lw=1.0, label="predicted (healthy model)")
    if diagnosis is not None:
        _fitted(ax, diagnosis, np.asarray(t, dtype=np.float64))
    ax.set_ylabel("position (% of stroke)")
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize=9, ncols=2, frameon=False)
    axr.plot(tp, 100 * rp, color="0.3", lw=0.8)
    axr.axhline(0, color="k", lw=0.5)
    axr.set_ylabel("residual\n(% of stroke)")
    e = result.energies
    starts, ends = t[e.start], t[e.end - 1] + dt
    score = result.score
    for a, b, s, bad in zip(starts, ends, score, result.faulty, strict=True):
        axe.plot([a, b], [s, s], color=FAULTY if bad else NORMAL, lw=2.5, solid_capstyle="butt")
        if bad:
            for axis in (ax, axr):
                axis.axvspan(a, b, color=FAULTY, alpha=0.08, lw=0)
    axe.axhline(
        result.threshold, color="k", ls="--", lw=1, label=f"threshold {result.threshold:.3g}"
    )
    rule = result.rule.get("rule", "")
    what = {
        "one-class": "residual energy $E_r$",
        "threshold": "residual energy $E_r$",
        "classifier": "P(faulty)",
    }.get(str(rule), "score")
    if rule in ("one-class", "threshold") and score.size and np.all(score > 0):
        axe.set_yscale("log")
        lo = min(float(score.min()), result.threshold)
        hi = max(float(score.max()), result.threshold)
        axe.set_ylim(lo / 2, hi * 2)
    axe.set_ylabel(f"{what}\nper window")
    axe.set_xlabel(xlabel)
    if xlabel != "time (s)":
        _date_ticks(axe)
    axe.plot([], [], color=NORMAL, lw=2.5, label="normal window")
    axe.plot([], [], color=FAULTY, lw=2.5, label="faulty window")
    # above the panel, as the top panel's: a legend inside would hide the highest windows
    axe.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=9, ncols=3, frameon=False)
    for axis in (ax, axr, axe):
        axis.grid(True, alpha=0.3)
        if fault_start_s is not None:
            axis.axvline(fault_start_s, color=FAULTY, ls=":", lw=1.2)
    if fault_start_s is not None:
        ax.annotate(
            "fault starts",
            (fault_start_s, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(4, -12),
            textcoords="offset points",
            color=FAULTY,
            fontsize=9,
        )
    k, n = int(result.faulty.sum()), result.n_windows
    fig.suptitle(
        f"{title}{': ' if title else ''}{k} of {n} windows of {result.window} samples faulty "
        f"({rule} rule)",
        fontsize=11,
    )
    return fig


def _x_axis(
    result: DetectionResult, t: NDArray[np.float64], dt: float, fault_start_s: float | None
) -> tuple[NDArray[np.float64], float, float | None, str]:
    """The trace's x values, sample time, fault start and axis label: seconds, or for a
    record with date-time stamps matplotlib's date numbers (days), in UTC."""
    if result.time is None or not result.time.has_clock:
        return t, dt, fault_start_s, "time (s)"
    from datetime import datetime

    from matplotlib.dates import date2num

    t0 = float(t[0])
    base = float(date2num(datetime.fromisoformat(str(result.time.stamp(t0)))))
    day = 86400.0
    x = base + (np.asarray(t, dtype=np.float64) - t0) / day
    fault = None if fault_start_s is None else base + (fault_start_s - t0) / day
    return x, dt / day, fault, "date and time (UTC)"


def _date_ticks(ax: Axes) -> None:
    from matplotlib.dates import AutoDateLocator, ConciseDateFormatter

    locator = AutoDateLocator()
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(ConciseDateFormatter(locator))


def _fitted(ax: Axes, diagnosis: Diagnosis, t: NDArray[np.float64]) -> None:
    """The top hypothesis's fitted faulty model over the samples it was fitted to."""
    best = diagnosis.best
    words = best.sentence if len(best.sentence) <= 60 else best.sentence[:57] + "..."
    label = f"fitted: {words}" + (" (unknown fault)" if diagnosis.unknown else "")
    at = 0
    for a, b in diagnosis.segments:
        ax.plot(t[a:b], 100 * best.prediction[at : at + b - a], color=FITTED, lw=1.2,
                ls="--", label=label if at == 0 else None)  # fmt: skip
        at += b - a


def plot_roc(
    curves: Mapping[str, RocCurve],
    path: str | os.PathLike[str],
    *,
    operating_far: float | None = None,
    title: str = "ROC of the one-class statistic (residual energy)",
) -> Path:
    """ROC curves, false-alarm rate on a log axis (where the operating points are)."""
    fig = Figure(figsize=(6.8, 5.2), layout="constrained")
    ax: Axes = fig.subplots()
    colours = ["#d62728", "#2ca02c", "#9467bd", "#8c564b", "#1f77b4"]
    for (label, c), col in zip(curves.items(), colours * 3, strict=False):
        far = np.maximum(c.false_alarm_rate, 1e-4)
        ax.step(
            far, 100 * c.detection_rate, where="post", color=col, label=f"{label} (AUC {c.auc:.4f})"
        )
    if operating_far is not None:
        ax.axvline(
            operating_far,
            color="k",
            ls="--",
            lw=1,
            label=f"calibrated false-alarm rate {100 * operating_far:g} %",
        )
    ax.set_xscale("log")
    ax.set_xlim(1e-4, 1)
    ax.set_ylim(-2, 102)
    ax.set_xlabel("false-alarm rate (fraction of healthy windows; 1e-4 = none seen)")
    ax.set_ylabel("detection rate (% of faulty windows)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    ax.set_title(title, fontsize=11)
    return _save(fig, path)
