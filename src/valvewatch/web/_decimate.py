"""Min/max decimation of a time series per pixel column, for charts of long spans.

A year of 160 s windows is ~197 000 points; a chart is ~1000 pixels wide. Each column
keeps the least and the greatest value that falls in it, so a single faulty window's
spike still shows at any zoom, and the chart draws what a full-resolution line would
(the envelope), from ``2 * points`` numbers instead of every sample.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import check_param

__all__ = ["Decimated", "minmax_decimate"]


@dataclass(frozen=True)
class Decimated:
    """Columns of a decimated series (only the columns that hold a point).

    Attributes
    ----------
    t : ndarray
        Time of each column: the mean time of its points, s.
    count : ndarray of int
        How many points fell in each column.
    lo, hi : dict of str to ndarray
        Per series, the least and greatest value in each column (NaN-free series).
    mean : dict of str to ndarray
        Per series, the mean of each column's values: the line a chart draws inside the
        envelope, so that a column of a fast-moving signal shows its level, not only its
        band.
    """

    t: NDArray[np.float64]
    count: NDArray[np.int64]
    lo: dict[str, NDArray[np.float64]]
    hi: dict[str, NDArray[np.float64]]
    mean: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def minmax_decimate(
    t: ArrayLike,
    series: dict[str, ArrayLike],
    start: float,
    stop: float,
    points: int,
) -> Decimated:
    """Bin ``t`` in ``[start, stop)`` into ``points`` equal columns; min and max per column.

    Parameters
    ----------
    t : array_like of shape (n,)
        Times, s, in increasing order.
    series : dict of str to array_like of shape (n,)
        The values to reduce.
    start, stop : float
        The span, s (``start < stop``); points outside it are dropped.
    points : int
        The number of columns (>= 1).

    Returns
    -------
    Decimated
        When the span holds at most ``points`` points, each point is its own column
        (``lo == hi``), so nothing is lost.

    Examples
    --------
    >>> d = minmax_decimate([0, 1, 2, 3], {"x": [5, 1, 7, 2]}, 0, 4, 2)
    >>> d.lo["x"].tolist(), d.hi["x"].tolist(), d.count.tolist()
    ([1.0, 2.0], [5.0, 7.0], [2, 2])
    """
    check_param("minmax_decimate", "points", points >= 1, "at least 1", points)
    check_param("minmax_decimate", "stop", stop > start, f"greater than start ({start})", stop)
    tt = np.asarray(t, dtype=np.float64)
    keep = (tt >= start) & (tt < stop)
    tt = tt[keep]
    vals = {k: np.asarray(v, dtype=np.float64)[keep] for k, v in series.items()}
    if tt.size <= points:
        ones = np.ones(tt.size, dtype=np.int64)
        copy = {k: v.copy() for k, v in vals.items()}
        return Decimated(tt, ones, vals, copy, {k: v.copy() for k, v in vals.items()})
    col = np.floor((tt - start) / (stop - start) * points).astype(np.int64)
    col = np.minimum(col, points - 1)
    starts = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    count = np.diff(np.r_[starts, tt.size]).astype(np.int64)
    t_mean = np.add.reduceat(tt, starts) / count
    lo = {k: np.minimum.reduceat(v, starts) for k, v in vals.items()}
    hi = {k: np.maximum.reduceat(v, starts) for k, v in vals.items()}
    mean = {k: np.add.reduceat(v, starts) / count for k, v in vals.items()}
    return Decimated(t_mean, count, lo, hi, mean)
