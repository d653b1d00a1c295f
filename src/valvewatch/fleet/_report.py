"""The plant picture: valves x time heat map of each window's score over its threshold."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._atomic import atomic_path
from .._errors import DataError, ParameterError
from ..ne107 import NE107
from ._layout import SUMMARY_FILE, summary_path, windows_path

__all__ = ["diagnosis_label", "plant_order", "plant_png", "plot_plant", "read_plant"]


def plant_order(summary: pd.DataFrame) -> pd.DataFrame:
    """Valves sorted by how early (alarm time, none last) and then how much they degrade."""
    s = summary[summary["state"] == "done"].copy()
    s["_alarm"] = s["alarm_time_s"].fillna(np.inf)
    s["_max"] = -s["max_ratio"].fillna(0.0)
    return s.sort_values(["_alarm", "_max", "valve"]).drop(columns=["_alarm", "_max"])


def read_plant(
    results: str | os.PathLike[str],
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, pd.DataFrame]]:
    """The summary of ``fleet detect`` results, its scored valves in :func:`plant_order`,
    and each scored valve's window start times and score / threshold ratios."""
    sp = summary_path(results)
    if not sp.is_file():
        raise DataError(f"{results}: no {SUMMARY_FILE}; run 'valvewatch fleet detect' first")
    summary = pd.read_parquet(sp)
    order = plant_order(summary)
    if order.empty:
        raise DataError(f"{results}: no valve was scored")
    frames = {
        v: pd.read_parquet(windows_path(results, v), columns=["start_time_s", "ratio"])
        for v in order["valve"]
    }
    return summary, order, frames


def diagnosis_label(r: Any) -> str | None:
    """A valve's diagnosis in a few words (``'input pressure offset -4.03 kPa'``) from its
    summary row (a mapping or a row tuple), or None when it has none."""
    fault = _get(r, "diagnosis_fault")
    if fault is None:
        return None
    if fault == "unknown":
        return "unknown fault"
    from ..diagnosis import hypothesis_kind

    try:
        label = hypothesis_kind(str(fault)).label
    except ParameterError:
        label = str(fault)
    size, unit = _get(r, "diagnosis_size"), _get(r, "diagnosis_unit")
    if size is None or not np.isfinite(float(size)):
        return label
    return f"{label} {float(size):+.3g} {unit or ''}".rstrip()


def _get(r: Any, key: str) -> Any:
    """A summary row's field, None when missing or NA (results written before it existed)."""
    x = r.get(key) if isinstance(r, dict) else getattr(r, key, None)
    return None if x is None or (not isinstance(x, str) and bool(pd.isna(x))) else x


def plant_png(order: pd.DataFrame, frames: dict[str, pd.DataFrame], *, bins: int = 200) -> bytes:
    """The heat map of the valves of ``order`` (see :func:`plot_plant`), as PNG bytes."""
    names = order["valve"].tolist()
    t_lo = min(f["start_time_s"].min() for f in frames.values() if len(f))
    t_hi = max(f["start_time_s"].max() for f in frames.values() if len(f))
    # no more bins than the longest valve has windows: no empty stripes between them
    bins = max(1, min(bins, max(len(f) for f in frames.values())))
    edges = np.linspace(t_lo, t_hi + 1e-9, bins + 1)
    grid = np.full((len(names), bins), np.nan)
    for i, v in enumerate(names):
        f = frames[v]
        if not len(f):
            continue
        k = np.clip(np.searchsorted(edges, f["start_time_s"].to_numpy(), "right") - 1, 0, bins - 1)
        r = np.maximum(f["ratio"].to_numpy(), 1e-3)
        row = np.full(bins, -np.inf)
        np.maximum.at(row, k, r)
        grid[i] = np.where(np.isfinite(row), row, np.nan)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    days = (edges - t_lo) / 86400.0
    fig, ax = plt.subplots(figsize=(10, max(2.5, 0.22 * len(names) + 1.5)))
    mesh = ax.pcolormesh(
        days,
        np.arange(len(names) + 1),
        grid,
        cmap="RdYlGn_r",
        norm=LogNorm(vmin=0.1, vmax=10.0),
        shading="flat",
    )
    labels = []
    for v, r in zip(names, order.itertuples(index=False), strict=True):
        d = diagnosis_label(r) if _get(r, "status") != NE107.NORMAL.label else None
        labels.append(v if d is None else f"{v}: {d}")
    ax.set_yticks(np.arange(len(names)) + 0.5, labels, fontsize=7)
    alarm = order["alarm_time_s"].to_numpy(dtype=float)
    hit = np.isfinite(alarm)
    if hit.any():
        ax.plot(
            (alarm[hit] - t_lo) / 86400.0,
            np.flatnonzero(hit) + 0.5,
            "k|",
            markersize=9,
            markeredgewidth=2,
            label=f"alarm (NE 107: {NE107.MAINTENANCE_REQUIRED.label})",
        )
        ax.legend(loc="lower left", fontsize=7, framealpha=0.8)
    ax.invert_yaxis()
    ax.set_xlabel("time since the first window, days")
    worst = order.iloc[0]
    status = str(worst["status"])
    ax.set_title(
        f"score / threshold per window (largest per bin); worst: {worst['valve']} ({status})"
    )
    fig.colorbar(mesh, ax=ax, label="score / threshold (1 = threshold)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def plot_plant(
    results: str | os.PathLike[str], out: str | os.PathLike[str], *, bins: int = 200
) -> list[str]:
    """Draw the heat map of ``fleet detect`` results into a PNG; return the valves in order.

    Each row is a valve, each column a time bin (``bins`` over the plant's span, at
    most as many as the longest valve has windows); the colour is the largest score /
    threshold of the valve's windows in the bin (log scale, 1 = the threshold); a
    black tick marks each valve's alarm. Valves are in :func:`plant_order`; the title
    names the worst (earliest alarm, then largest excess).
    """
    _, order, frames = read_plant(results)
    png = plant_png(order, frames, bins=bins)
    with atomic_path(out) as tmp:
        Path(tmp).write_bytes(png)
    return order["valve"].tolist()
