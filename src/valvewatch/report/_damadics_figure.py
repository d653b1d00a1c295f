"""The figure of one DAMADICS Step I scenario: fault signal, residuals, decision."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..evaluation.damadics import RESIDUALS, ScenarioTrace
from ._figures import FAULTY, NORMAL, PRED, _save

__all__ = ["plot_damadics_scenario"]

_NAMES = {"x": "stem position X'", "flow": "flow F'"}


def plot_damadics_scenario(trace: ScenarioTrace, path: str | os.PathLike[str]) -> Path:
    """Draw one scenario and write it as a PNG (atomically).

    Four panels on one time axis (s): the fault strength ``fs(t)``; the position residual
    ``X' - X_hat`` (fraction of stroke); the flow residual ``(F' - F_hat) / spread`` (in
    healthy standard deviations); each rule's window energy over its threshold (log scale)
    with the detection decision DD shaded. The benchmark's time zones ``t_on``, ``t_from``,
    ``t_hor`` are marked, and the title carries the indices.
    """
    rec, sc, ix = trace.record, trace.scenario, trace.indices
    t = rec.time_s
    fig = Figure(figsize=(11, 9), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(t, rec.strength, color=FAULTY)
    axes[0].set_ylabel("fault strength $f_s$")
    axes[0].set_ylim(-0.05, 1.05)
    for ax, name in zip(axes[1:3], RESIDUALS, strict=True):
        ax.plot(t, trace.residual(name), color=NORMAL, lw=0.6)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(
            "$X' - \\hat{X}$ (stroke)" if name == "x" else "$(F' - \\hat{F})\\,/\\,\\sigma_F$"
        )
    ax = axes[3]
    colours = {"x": NORMAL, "flow": PRED}
    for name in RESIDUALS:
        ratio = trace.score[name] / trace.threshold[name]
        ax.semilogy(t, np.maximum(ratio, 1e-3), color=colours[name], lw=0.7,
                    label=f"{_NAMES[name]}: energy / threshold")  # fmt: skip
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    lo, hi = 1e-3, max(10.0, float(np.nanmax([np.nanmax(trace.score[n] / trace.threshold[n])
                                               for n in RESIDUALS])) * 1.5)  # fmt: skip
    ax.set_ylim(lo, hi)
    ax.fill_between(t, lo, hi, where=trace.decision, color=FAULTY, alpha=0.15, step="post",
                    label="decision DD: faulty")  # fmt: skip
    ax.set_ylabel("window energy / threshold")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper left", fontsize=8)
    z = ix.zones
    for a in axes:
        for when, style in ((z.t_on, ":"), (z.t_from, "--"), (z.t_hor, ":")):
            a.axvline(when, color="0.4", lw=0.8, ls=style)
    axes[0].text(z.t_on, 1.0, " $t_{on}$", va="top", fontsize=8)
    axes[0].text(z.t_from, 1.0, " $t_{from}$", va="top", fontsize=8)
    axes[0].text(z.t_hor, 1.0, " $t_{hor}$", va="top", fontsize=8)

    def fmt(v: float | None, unit: str = "") -> str:
        return "-" if v is None else f"{v:.3g}{unit}"

    fig.suptitle(
        f"DAMADICS {sc.label} on {trace.actuator}: t_dt {fmt(ix.t_dt, ' s')}, "
        f"r_fd {ix.r_fd:.3f}, r_td {ix.r_td:.3f}, f_sd {fmt(ix.f_sd)}, "
        f"{'detected' if ix.detected else 'not detected'}"
    )
    return _save(fig, path)
