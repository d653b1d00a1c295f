"""Time stamps: parsing, ordering, duplicates, and putting samples on a fixed grid.

Policy (documented in docs/real-data.md):

- A time column holds seconds (any numbers) or date-times (ISO 8601 text, with or
  without a time zone, or any format pandas can infer, or ``time_format``).
  Date-times with a zone are converted to UTC; ``time_s`` counts seconds from the
  first stamp.
- Time must not go backwards (error naming the line). Repeated stamps are
  *duplicates*: by default the last row of each group is kept (a historian's
  correction overwrites the value), or the first, or the mean, or it is an error.
- If the stamps are evenly spaced at ``dt`` (within 0.1 % of ``dt``) and no value is
  missing, the rows are the samples, unchanged. Otherwise every signal is put on
  the grid ``t0 + k dt`` (``t0`` the first time all signals have a value): a grid
  point on a sample takes it; between two samples at most ``max_gap`` apart it
  takes the linear interpolation (or the earlier value, policy ``"previous"``);
  across a longer step (a gap, or a stretch of missing values) there are no
  samples, and the record is split into segments there. Nothing is ever
  interpolated across a gap.
"""

from __future__ import annotations

import itertools
import logging
import re
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import _limits
from .._errors import DataError
from ._table import RawTable

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Grid", "ParsedTime", "dedupe", "parse_time", "regularise", "runs"]

DUPLICATE_POLICIES = ("last", "first", "mean", "error")
RESAMPLE_POLICIES = ("linear", "previous")
_TZ = re.compile(r"(?:Z|[+-]\d{2}:?\d{2})$", re.IGNORECASE)
_REGULAR_TOL = 1e-3
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")

#: A step back of more than this (s) ends a leap of the clock: samples stamped ahead of
#: the ones after them (see :func:`dedupe`); shorter steps back are errors.
LEAP_S = 3600.0 + 1e-6

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ParsedTime:
    """Seconds of each row (NaN where the time cell is empty)."""

    seconds: NDArray[np.float64]
    kind: str
    start: str | None


def _from_datetimes(dt: pd.Series, kind: str) -> ParsedTime:
    if getattr(dt.dt, "tz", None) is not None:
        dt = dt.dt.tz_convert("UTC")
        first_stamp = dt.dropna()
        start = first_stamp.iloc[0].isoformat() if len(first_stamp) else None
        naive = dt.dt.tz_localize(None)
    else:
        first_stamp = dt.dropna()
        start = first_stamp.iloc[0].isoformat() if len(first_stamp) else None
        naive = dt
    ns = naive.to_numpy(dtype="datetime64[ns]").view(np.int64)
    nat = np.iinfo(np.int64).min
    valid = ns != nat
    out = np.full(ns.shape, np.nan)
    if valid.any():
        ref = ns[valid][0]
        out[valid] = (ns[valid] - ref).astype(np.float64) / 1e9
    return ParsedTime(out, kind, start)


def parse_time(
    table: RawTable,
    col: int,
    *,
    rows: NDArray[np.bool_] | None = None,
    time_format: str | None = None,
) -> ParsedTime:
    """Seconds of each row from the time column ``col``.

    Raises
    ------
    DataError
        A cell that is neither a number nor a date-time, or a mix of stamps with and
        without a time zone; the message names the line.
    """
    numeric = table.numeric_columns()
    if numeric is not None:  # plain numbers (finite): seconds
        v = numeric[col] if rows is None else numeric[col][rows]
        return ParsedTime(v.astype(np.float64, copy=False), "seconds", None)
    import pandas as pd

    s = table.frame[col]
    if rows is not None:
        s = s[rows]
    label = table.label(col)
    if pd.api.types.is_datetime64_any_dtype(s.dtype):
        aware = getattr(s.dt, "tz", None) is not None
        return _from_datetimes(s, "datetime-utc" if aware else "datetime")
    if pd.api.types.is_numeric_dtype(s.dtype) and not pd.api.types.is_bool_dtype(s.dtype):
        v = s.to_numpy(dtype=np.float64, na_value=np.nan)
        if np.isinf(v).any():
            k = int(np.flatnonzero(np.isinf(v))[0])
            raise DataError(
                f"{table.source}: {table.where(s.index[k])}, time column {label}: not finite"
            )
        return ParsedTime(v, "seconds", None)
    txt = s.astype("string").str.strip()
    nonempty = (txt.notna() & (txt != "")).to_numpy(dtype=bool)
    if not nonempty.any():
        raise DataError(f"{table.source}: time column {label} is empty")
    first = str(txt[nonempty].iloc[0])
    if time_format is None and _NUMBER.match(first.replace(",", ".")):
        num = txt.str.replace(",", ".", regex=False) if table.decimal == "," else txt
        nums = pd.to_numeric(num, errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan)
        if np.all(np.isfinite(nums[nonempty])):
            return ParsedTime(nums, "seconds", None)
    has_tz = bool(_TZ.search(first)) and bool(re.match(r"^\d{4}-\d{2}-\d{2}", first))
    if has_tz:
        zoned = txt.str.contains(r"(?:Z|z|[+-]\d{2}:?\d{2})$", regex=True).fillna(False)
        lacking = nonempty & ~zoned.to_numpy(dtype=bool)
        if lacking.any():
            k = int(np.flatnonzero(lacking)[0])
            raise DataError(
                f"{table.source}: {table.where(s.index[k])}, time column {label}: "
                f"{str(txt.iloc[k])!r} has no time zone while the first stamp {first!r} has one"
            )
    fmt = time_format or "ISO8601"
    cells = txt.where(pd.Series(nonempty, index=txt.index), None)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            parsed = pd.to_datetime(cells, format=fmt, utc=has_tz, errors="coerce")
            if time_format is None and parsed[nonempty].isna().any():
                dayfirst = bool(re.match(r"^\d{1,2}\.\d{1,2}\.\d{2,4}", first))
                alt = pd.to_datetime(cells, utc=has_tz, errors="coerce", dayfirst=dayfirst)
                if alt[nonempty].isna().sum() < parsed[nonempty].isna().sum():
                    parsed = alt
    except (ValueError, TypeError, OverflowError) as exc:
        msg = (str(exc).strip().splitlines() or ["cannot parse"])[0]
        if "zone" in msg.lower() or "offset" in msg.lower():
            msg = "mixes stamps with and without a time zone, or several zones without utc"
        raise DataError(f"{table.source}: time column {label}: {msg[:160]}") from exc
    bad = nonempty & parsed.isna().to_numpy(dtype=bool)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        cell = str(txt.iloc[k])
        raise DataError(
            f"{table.source}: {table.where(s.index[k])}, time column {label}: cannot read "
            f"{cell[:40]!r} as a time (seconds, or ISO 8601 such as 2024-06-27T21:55:00+02:00;"
            " use time_format)"
        )
    return _from_datetimes(parsed, "datetime-utc" if has_tz else "datetime")


def dedupe(
    t: NDArray[np.float64],
    values: list[NDArray[np.float64]],
    rows: NDArray[np.int64],
    *,
    policy: str,
    table: RawTable,
    time_label: str,
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]], NDArray[np.int64], int]:
    """Check that time does not go backwards and merge repeated stamps.

    ``t`` holds no NaN; ``rows`` are the file rows of the samples (for messages).
    Returns the new time, values, rows and the number of rows merged away.

    A clock that leaps (stamps jump ahead by more than :data:`LEAP_S`, then come back)
    is not an error: the samples are taken in the order of their stamps, so the leaped
    ones stand apart, a gap on each side splits the record there, and nothing is filled
    (the record's memory is its samples, whatever the stamps). Any other step back (a
    daylight-saving repeat, stamps out of order by less than an hour) is an error.
    """
    step = np.diff(t)
    back = np.flatnonzero(step < 0)
    if back.size and bool(np.all(-step[back] > LEAP_S)):
        order = np.argsort(t, kind="stable")
        moved = int(np.count_nonzero(order != np.arange(t.size)))
        logger.warning(
            "%s: time column %s leaps %d time(s) by more than %g s and comes back; %d "
            "samples are taken in the order of their stamps (the record is split there)",
            table.source, time_label, back.size, LEAP_S, moved,
        )  # fmt: skip
        t, values, rows = t[order], [v[order] for v in values], rows[order]
        step = np.diff(t)
        back = np.flatnonzero(step < 0)
    if back.size:
        k = int(back[0]) + 1
        hint = ""
        if t[k - 1] - t[k] <= 3600 + 1e-6 and t[k - 1] - t[k] >= 1800:
            hint = " (a daylight-saving change? export the stamps with their UTC offset)"
        raise DataError(
            f"{table.source}: {table.where(rows[k])}, time column {time_label}: time is not "
            f"increasing, it goes backwards ({t[k]:g} s after {t[k - 1]:g} s){hint}"
        )
    dup = step == 0
    n_dup = int(np.count_nonzero(dup))
    if n_dup == 0:
        return t, values, rows, 0
    if policy == "error":
        k = int(np.flatnonzero(dup)[0]) + 1
        raise DataError(
            f"{table.source}: {table.where(rows[k])}, time column {time_label}: the time stamp "
            "repeats the previous row (use duplicates='last', 'first' or 'mean')"
        )
    starts = np.flatnonzero(np.r_[True, ~dup])
    if policy == "first":
        keep = starts
        return t[keep], [v[keep] for v in values], rows[keep], n_dup
    ends = np.r_[starts[1:], t.size] - 1
    if policy == "last":
        return t[ends], [v[ends] for v in values], rows[ends], n_dup
    out = []
    for v in values:
        ok = ~np.isnan(v)
        sums = np.add.reduceat(np.where(ok, v, 0.0), starts)
        cnt = np.add.reduceat(ok.astype(np.float64), starts)
        with np.errstate(invalid="ignore", divide="ignore"):
            out.append(np.where(cnt > 0, sums / np.maximum(cnt, 1), np.nan))
    return t[starts], out, rows[starts], n_dup


def runs(keep: NDArray[np.int64]) -> tuple[tuple[int, int], ...]:
    """Half-open ranges (in positions of ``keep``) of consecutive values of ``keep``."""
    if keep.size == 0:
        return ()
    breaks = np.flatnonzero(np.diff(keep) != 1) + 1
    bounds = np.r_[0, breaks, keep.size]
    return tuple((int(a), int(b)) for a, b in itertools.pairwise(bounds))


@dataclass(frozen=True)
class Grid:
    """Samples on a fixed time grid."""

    time: NDArray[np.float64]
    values: list[NDArray[np.float64]]
    segments: tuple[tuple[int, int], ...]
    resampled: bool
    filled: int
    keep: NDArray[np.int64] | None  # grid positions kept (None: the file's own rows)
    grid: NDArray[np.float64] | None


def is_regular(t: NDArray[np.float64], dt: float) -> bool:
    """Whether every step of ``t`` is ``dt`` to ``_REGULAR_TOL``; looked at a chunk at a
    time (the steps of a long record would be three copies of it)."""
    for a in range(0, max(t.size - 1, 0), _REGULAR_CHUNK):
        step = np.diff(t[a : a + _REGULAR_CHUNK + 1])
        if not np.max(np.abs(step - dt)) <= _REGULAR_TOL * dt:  # NaN: not regular
            return False
    return True


#: Samples whose steps :func:`is_regular` looks at at once.
_REGULAR_CHUNK = 1 << 16


def resample_one(
    t: NDArray[np.float64],
    v: NDArray[np.float64],
    grid: NDArray[np.float64],
    *,
    dt: float,
    max_gap: float,
    policy: str,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Values of the series ``(t, v)`` (no NaN) on ``grid``, and which are exact samples.

    Grid points across a step longer than ``max_gap``, or outside the series, are NaN.
    """
    eps = 1e-6 * dt
    out = np.full(grid.shape, np.nan)
    if t.size == 0:
        return out, np.zeros(grid.shape, dtype=bool)
    idx = np.searchsorted(t, grid + eps, side="right") - 1
    inside = idx >= 0
    i = np.clip(idx, 0, t.size - 1)
    exact = inside & (np.abs(t[i] - grid) <= eps)
    j = np.minimum(i + 1, t.size - 1)
    step = t[j] - t[i]
    bridge = inside & ~exact & (j > i) & (step <= max_gap + eps)
    out[exact] = v[i[exact]]
    if policy == "previous":
        out[bridge] = v[i[bridge]]
    else:
        a, b = i[bridge], j[bridge]
        frac = (grid[bridge] - t[a]) / (t[b] - t[a])
        out[bridge] = v[a] + frac * (v[b] - v[a])
    return out, exact


#: Grid steps from the first sample beyond which a time stamp is refused (2**53: the
#: largest count a float holds exactly).
_MAX_STEP = float(2**53)


def _grid_steps(
    t: NDArray[np.float64], t0: float, t1: float, *, dt: float, max_gap: float, source: str
) -> NDArray[np.int64]:
    """Steps ``k`` of the grid ``t0 + k dt`` that can hold a value of the series stamped ``t``.

    Only the stretches of ``t`` without a step longer than ``max_gap`` are covered (a grid
    point in a longer gap has no value), so the grid grows with the samples, not with the
    time they span: a sparse tail or a stray stamp far away adds a few points, not a grid
    of billions. More than :data:`valvewatch._limits.MAX_SAMPLES` points are refused
    before they are made.
    """
    eps = 1e-6 * dt
    brk = np.flatnonzero(np.diff(t) > max_gap + eps)
    a = np.maximum(t[np.r_[0, brk + 1]], t0)
    b = np.minimum(t[np.r_[brk, t.size - 1]], t1)
    lo = np.ceil((a - t0) / dt - 1e-6)
    hi = np.floor((b - t0) / dt + 1e-6)
    use = hi >= lo
    lo, hi = lo[use], hi[use]
    if hi.size and not float(hi[-1]) < _MAX_STEP:
        # beyond 2**53 steps a step count is no longer exact, nor castable to int64
        raise DataError(
            f"{source}: a time stamp lies {float(b[-1] - t0):.3g} s after the first, more "
            f"steps of dt {dt:g} s than a record can count (2**53); check the time column "
            "and its unit, or read a part with start/end",
            params=("dt",),
        )
    total = float(np.sum(hi - lo + 1))
    limit = _limits.MAX_SAMPLES
    if not total <= limit:
        raise DataError(
            f"{source}: the time stamps span {t1 - t0:g} s, which at dt {dt:g} s would be "
            f"{total:.3g} samples (the limit is {limit:,} samples a record may hold in "
            "memory); check the time column and its unit, give a larger dt, or read a part "
            "with start/end",
            params=("dt",),
        )
    counts = (hi - lo + 1).astype(np.int64)
    if counts.size == 0:
        return np.zeros(0, dtype=np.int64)
    # the concatenation of the ranges lo..hi, without a Python loop over stretches
    offsets = np.repeat(lo.astype(np.int64) - np.r_[0, np.cumsum(counts)[:-1]], counts)
    return np.arange(int(counts.sum()), dtype=np.int64) + offsets


def regularise(
    series: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    *,
    dt: float,
    max_gap: float,
    policy: str,
    source: str,
) -> Grid:
    """Put every series ``(t, v)`` (increasing ``t``, no NaN) on one grid of step ``dt``.

    Raises
    ------
    DataError
        The series do not overlap in time, or no grid point has every signal.
    """
    t0 = max(float(t[0]) for t, _ in series)
    t1 = min(float(t[-1]) for t, _ in series)
    if t1 < t0:
        raise DataError(f"{source}: the input and output signals do not overlap in time")
    k = _grid_steps(series[0][0], t0, t1, dt=dt, max_gap=max_gap, source=source)
    n = int(k.size)
    grid: NDArray[np.float64] = t0 + k.astype(np.float64) * dt
    ok = np.ones(n, dtype=bool)
    all_exact = np.ones(n, dtype=bool)
    values = []
    for t, v in series:
        g, exact = resample_one(t, v, grid, dt=dt, max_gap=max_gap, policy=policy)
        ok &= ~np.isnan(g)
        all_exact &= exact
        values.append(g)
    keep = np.flatnonzero(ok)
    if keep.size == 0:
        raise DataError(
            f"{source}: no sample time has every signal (gaps longer than max_gap "
            f"{max_gap:g} s everywhere)"
        )
    return Grid(
        time=grid[keep],
        values=[g[keep] for g in values],
        segments=runs(k[keep]),
        resampled=True,
        filled=int(np.count_nonzero(ok & ~all_exact)),
        keep=keep,
        grid=grid,
    )
