"""A valve's health figures from its stored position trace and window scores.

What a valve technician reads beside the fault detector's verdict, as positioner
diagnostics and asset managers give them:

- **travel** accumulated, % of stroke (and full strokes), and **reversals** of direction
  (two make a cycle), both counted through a deadband (a backlash of ``deadband_pct``) so
  that measurement noise neither adds travel nor turns into reversals; a gap in the
  samples starts afresh (what the valve did meanwhile is not known);
- **time at the stops**: time within ``stop_band_pct`` of 0 % and of 100 % of stroke;
- a **position histogram**: time spent in each band of the stroke;
- the **signature**: input against position (the cells of a grid the samples visit);
- a **trend projection** of the residual: a robust line (Theil-Sen over block medians) of
  the windows' residual rms, and when it reaches the limit that the rule's threshold sets.

Everything here is a function of arrays; the dashboard's reader hands it the trace.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import check_param

__all__ = [
    "ValveHealth",
    "backlash_travel",
    "residual_projection",
    "signature_cells",
    "valve_health",
]

#: The most blocks the projection's line is fitted to (block medians of the windows).
PROJECTION_BLOCKS = 200
#: The fewest windows a trend is fitted to.
MIN_TREND_WINDOWS = 10
#: Beyond this many days a projection is "no trend" (it says nothing a plant can plan on).
MAX_PROJECTION_DAYS = 3650.0
_DAY = 86400.0


def _gaps(t: NDArray[np.float64]) -> tuple[NDArray[np.bool_], float]:
    """Where a new stretch starts (a gap over 3 sample times), and the sample time."""
    d = np.diff(t)
    dt = float(np.median(d)) if d.size else 0.0
    starts = np.zeros(t.size, dtype=bool)
    if t.size:
        starts[0] = True
        starts[1:] = d > 3 * dt
    return starts, dt


def _backlash_kernel() -> Any:
    import numba

    @numba.njit(cache=True)
    def run(x: Any, starts: Any, half: float) -> tuple[float, int]:
        out = x[0]
        direction = 0
        travel = 0.0
        reversals = 0
        for i in range(x.size):
            if starts[i]:
                out = x[i]
                direction = 0
                continue
            new = out
            if out < x[i] - half:
                new = x[i] - half
            elif out > x[i] + half:
                new = x[i] + half
            d = new - out
            if d != 0.0:
                s = 1 if d > 0.0 else -1
                if direction != 0 and s != direction:
                    reversals += 1
                direction = s
                travel += abs(d)
                out = new
        return travel, reversals

    return run


_KERNEL: list[Any] = []


def backlash_travel(
    x: ArrayLike, deadband: float, starts: ArrayLike | None = None
) -> tuple[float, int]:
    """Travel and reversals of ``x`` seen through a backlash of width ``deadband``.

    The backlash's output follows ``x`` only once ``x`` is more than ``deadband / 2``
    away from it, so a wobble smaller than the deadband moves nothing. ``starts`` marks
    the samples where a new stretch begins (the output jumps there, uncounted).

    Returns
    -------
    travel : float
        Sum of the output's moves, in ``x``'s units.
    reversals : int
        Changes of the output's direction.

    >>> t = np.arange(0, 1000, 0.1)  # 10 cycles of +-40 %: 39.5 + 19 * 79 + 38.75
    >>> travel, reversals = backlash_travel(50 + 40 * np.sin(2 * np.pi * t / 100), 1.0)
    >>> reversals, round(travel)
    (20, 1579)
    """
    xa = np.ascontiguousarray(x, dtype=np.float64)
    check_param("backlash_travel", "deadband", math.isfinite(deadband) and deadband >= 0,
                "a number >= 0", deadband)  # fmt: skip
    if xa.size == 0:
        return 0.0, 0
    s = np.zeros(xa.size, dtype=np.bool_) if starts is None else np.asarray(starts, np.bool_)
    s = s.copy()
    s[0] = True
    if not _KERNEL:
        _KERNEL.append(_backlash_kernel())
    travel, reversals = _KERNEL[0](xa, s, deadband / 2)
    return float(travel), int(reversals)


@dataclass(frozen=True)
class ValveHealth:
    """A valve's health figures over a stretch of its trace (see the module notes).

    Attributes
    ----------
    samples : int
        Samples used.
    seconds : float
        Time they cover, s (gaps left out).
    travel_pct : float
        Accumulated travel, % of stroke.
    strokes : float
        The same in full strokes (``travel_pct / 100``).
    reversals : int
        Changes of direction; ``cycles`` is half of it.
    cycles : float
    time_at_low_s, time_at_high_s : float
        Time within ``stop_band_pct`` of 0 % and of 100 % of stroke, s.
    histogram_edges_pct : list of float
        Edges of the position bands, % of stroke (``bins + 1``).
    histogram_s : list of float
        Time in each band, s.
    deadband_pct, stop_band_pct : float
        The deadband of travel and reversals, and the band of a stop, % of stroke.
    position_range : (float, float)
        The position's engineering values at 0 % and 100 % of stroke.
    """

    samples: int
    seconds: float
    travel_pct: float
    strokes: float
    reversals: int
    cycles: float
    time_at_low_s: float
    time_at_high_s: float
    histogram_edges_pct: list[float]
    histogram_s: list[float]
    deadband_pct: float
    stop_band_pct: float
    position_range: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict."""
        d = asdict(self)
        d["position_range"] = list(self.position_range)
        return d


def valve_health(
    t: ArrayLike,
    position: ArrayLike,
    *,
    position_range: tuple[float, float] = (0.0, 100.0),
    deadband_pct: float = 1.0,
    stop_band_pct: float = 1.0,
    bins: int = 20,
) -> ValveHealth:
    """Travel, reversals, time at the stops and the position histogram of a trace.

    Parameters
    ----------
    t : array_like of shape (n,)
        Sample times, s, increasing.
    position : array_like of shape (n,)
        Measured position in engineering units.
    position_range : (float, float)
        The position's values at 0 % and at 100 % of stroke.
    deadband_pct : float
        The deadband through which travel and reversals are counted, % of stroke.
    stop_band_pct : float
        How near a stop counts as at it, % of stroke.
    bins : int
        Bands of the histogram over 0..100 % of stroke.
    """
    ta = np.asarray(t, dtype=np.float64)
    ya = np.asarray(position, dtype=np.float64)
    o = "valve_health"
    check_param(o, "position", ya.shape == ta.shape and ya.ndim == 1, "a 1-D array like t",
                ya.shape)  # fmt: skip
    lo, hi = (float(v) for v in position_range)
    check_param(o, "position_range", math.isfinite(lo) and math.isfinite(hi) and hi != lo,
                "two different finite values", position_range)  # fmt: skip
    check_param(o, "bins", isinstance(bins, int) and 1 <= bins <= 1000, "1..1000", bins)
    ok = np.isfinite(ta) & np.isfinite(ya)
    ta, pct = ta[ok], 100.0 * (ya[ok] - lo) / (hi - lo)
    starts, dt = _gaps(ta)
    travel, reversals = backlash_travel(pct, deadband_pct, starts)
    # each sample stands for the time to the next one (at most one sample time)
    weight = np.minimum(np.diff(ta, append=ta[-1] + dt if ta.size else 0.0), dt)
    edges = np.linspace(0.0, 100.0, bins + 1)
    hist, _ = np.histogram(np.clip(pct, 0.0, 100.0), bins=edges, weights=weight)
    return ValveHealth(
        samples=int(ta.size),
        seconds=float(weight.sum()),
        travel_pct=travel,
        strokes=travel / 100.0,
        reversals=reversals,
        cycles=reversals / 2,
        time_at_low_s=float(weight[pct <= stop_band_pct].sum()),
        time_at_high_s=float(weight[pct >= 100.0 - stop_band_pct].sum()),
        histogram_edges_pct=edges.tolist(),
        histogram_s=hist.tolist(),
        deadband_pct=float(deadband_pct),
        stop_band_pct=float(stop_band_pct),
        position_range=(lo, hi),
    )


def signature_cells(
    u: ArrayLike, y: ArrayLike, cells: int = 160, t: ArrayLike | None = None
) -> dict[str, Any]:
    """The input-versus-position signature as the cells of a ``cells`` x ``cells`` grid.

    The path from each sample to the next is drawn into the grid over the data's range
    (a point in every cell it crosses), so a fast stroke is a line and not a few dots;
    the answer lists each visited cell's centre and how often the path passed it, so a
    day of samples draws in a few thousand squares and a single excursion still shows.
    With ``t`` (the sample times), a gap of over 3 sample times breaks the path.

    Returns
    -------
    dict
        ``x``, ``y`` (cell centres, the input's and the position's units), ``n`` (points
        of the path per cell), ``cells``, ``samples``, and the grid's ``x_range`` and
        ``y_range``.

    >>> d = signature_cells([0.0, 1.0], [0.0, 1.0], cells=4)
    >>> d["samples"], len(d["x"])  # the diagonal crosses the four cells on it
    (2, 4)
    """
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    ok = np.isfinite(ua) & np.isfinite(ya)
    starts = None
    if t is not None:
        starts, _ = _gaps(np.asarray(t, dtype=np.float64)[ok])
    ua, ya = ua[ok], ya[ok]
    out: dict[str, Any] = {"cells": cells, "samples": int(ua.size), "x": [], "y": [], "n": []}
    if ua.size == 0:
        out |= {"x_range": None, "y_range": None}
        return out
    ranges = []
    grid = []
    for a in (ua, ya):
        a0, a1 = float(a.min()), float(a.max())
        if a1 - a0 < 1e-12:
            a0, a1 = a0 - 0.5, a1 + 0.5
        ranges.append((a0, a1))
        grid.append(np.clip((a - a0) / (a1 - a0) * cells, 0.0, cells - 1e-9))
    gx, gy = _path(grid[0], grid[1], starts)
    key, n = np.unique(gx.astype(np.int64) * cells + gy.astype(np.int64), return_counts=True)
    ix, iy = np.divmod(key, cells)
    (x0, x1), (y0, y1) = ranges
    out |= {
        "x": (x0 + (ix + 0.5) * (x1 - x0) / cells).tolist(),
        "y": (y0 + (iy + 0.5) * (y1 - y0) / cells).tolist(),
        "n": n.tolist(),
        "x_range": [x0, x1],
        "y_range": [y0, y1],
    }
    return out


def _path(
    gx: NDArray[np.float64], gy: NDArray[np.float64], starts: NDArray[np.bool_] | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points along the path through grid coordinates, one at least in each cell crossed."""
    if gx.size < 2:
        return gx, gy
    dx, dy = np.diff(gx), np.diff(gy)
    steps = np.maximum(1, np.ceil(np.maximum(np.abs(dx), np.abs(dy)))).astype(np.int64)
    if starts is not None:
        steps[starts[1:]] = 1  # a gap: no line across it (its end point stays)
    offset = np.arange(int(steps.sum())) - np.repeat(np.cumsum(steps) - steps, steps)
    frac = offset / np.repeat(steps, steps)
    seg = np.repeat(np.arange(steps.size), steps)
    joined = np.ones(seg.size, dtype=bool)
    if starts is not None:
        joined = ~np.repeat(starts[1:], steps) | (frac == 0)
        frac = np.where(joined, frac, 0.0)
    px = np.r_[gx[seg] + frac * dx[seg], gx[-1]]
    py = np.r_[gy[seg] + frac * dy[seg], gy[-1]]
    return px, py


def _blocks(t: NDArray[np.float64], v: NDArray[np.float64], k: int) -> tuple[Any, Any]:
    """Medians of ``k`` blocks of equal count (the arrays themselves when shorter)."""
    if t.size <= k:
        return t, v
    parts = np.array_split(np.arange(t.size), k)
    return (np.array([np.median(t[p]) for p in parts]), np.array([np.median(v[p]) for p in parts]))


def _days(x: float) -> str:
    if x < 1:
        return "less than a day"
    n = round(x) if x < 20 else int(round(x, -1 if x < 200 else -2))
    return f"about {n} day" + ("" if n == 1 else "s")


def residual_projection(
    t: ArrayLike, residual_pct: ArrayLike, limit_pct: float | None
) -> dict[str, Any]:
    """When the windows' residual reaches its limit, from a robust line through them.

    The windows (``t``: end times, Unix s; ``residual_pct``: their residual rms, % of
    stroke) are reduced to the medians of at most :data:`PROJECTION_BLOCKS` blocks and a
    Theil-Sen line is fitted with its 90 % interval of the slope. A rising trend is one
    whose whole interval is above zero; the line's value at the last window is the level
    now, and the limit is reached after ``(limit - level) / slope``.

    Returns
    -------
    dict
        ``trend`` (``"rising"``, ``"none"`` or ``"too few windows"``), ``slope_pct_per_day``,
        ``level_pct`` (the line at the last window), ``limit_pct``, ``days_to_limit``
        (None without a rising trend or limit; 0 at or above it) and ``words``.
    """
    ta = np.asarray(t, dtype=np.float64)
    va = np.asarray(residual_pct, dtype=np.float64)
    ok = np.isfinite(ta) & np.isfinite(va)
    ta, va = ta[ok], va[ok]
    out: dict[str, Any] = {
        "trend": "too few windows",
        "slope_pct_per_day": None,
        "level_pct": None,
        "limit_pct": limit_pct,
        "days_to_limit": None,
        "windows": int(ta.size),
    }
    if ta.size < MIN_TREND_WINDOWS or float(ta[-1] - ta[0]) <= 0:
        out["words"] = f"no trend: {ta.size} windows are too few for one"
        return out
    from scipy import stats

    bt, bv = _blocks(ta, va, PROJECTION_BLOCKS)
    x = (bt - bt[-1]) / _DAY  # days, 0 at the last block
    slope, intercept, low, _high = stats.theilslopes(bv, x, alpha=0.90)
    level = float(intercept)  # the line at the last block
    out |= {"slope_pct_per_day": float(slope), "level_pct": level}
    has_limit = limit_pct is not None and math.isfinite(limit_pct)
    if has_limit and level >= float(limit_pct):  # type: ignore[arg-type]
        out |= {"trend": "rising" if low > 0 else "none", "days_to_limit": 0.0}
        out["words"] = f"at the limit now: {level:.2g} % of stroke against {limit_pct:.2g} %"
        return out
    if not low > 0:
        out |= {"trend": "none", "words": "no trend: the residual is not rising"}
        return out
    out["trend"] = "rising"
    rate = f"rising {slope:.2g} % of stroke a day"
    if not has_limit:
        out["words"] = f"{rate}; no limit on the residual's scale to project to"
        return out
    days = (float(limit_pct) - level) / float(slope)  # type: ignore[arg-type]
    if days > MAX_PROJECTION_DAYS:
        out |= {"trend": "none", "words": f"no trend: {rate}, the limit over 10 years away"}
        return out
    out["days_to_limit"] = days
    out["words"] = f"reaches the limit in {_days(days)} ({rate})"
    return out
