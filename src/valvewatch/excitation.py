"""Input signals that excite a valve: the paper's band-limited uniform noise and friends.

All functions are pure: ``(n, ..., rng) -> ndarray of shape (n,)``, values in
the normalised input range (0..1 spans 20..100 kPa for the paper's valve).
The same arguments and seed always give the same signal.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._rng import RngLike, as_generator
from ._validation import FINITE, Interval, check, require

__all__ = [
    "EXCITATIONS",
    "band_limited_uniform",
    "excitation_signal",
    "filtered_uniform",
    "multilevel",
    "ramp",
    "steps",
]


_POSITIVE_INT = Interval(int, 1, None)


def _check_n(n: int) -> int:
    check(None, "n", n, _POSITIVE_INT)
    return int(n)


def _check_range(low: float, high: float) -> None:
    check(None, "low", low, FINITE)
    above = Interval(float, low, None, "neither").holds(high)
    require(above, "high", f"a finite number above 'low' ({low!r})", high)


def _check_holds(min_hold: int, max_hold: int) -> None:
    check(None, "min_hold", min_hold, _POSITIVE_INT)
    ok = Interval(int, min_hold, None).holds(max_hold)
    require(ok, "max_hold", f"an integer >= 'min_hold' ({min_hold!r})", max_hold)


def _held(values: NDArray[np.float64], holds: NDArray[np.int64], n: int) -> NDArray[np.float64]:
    return np.repeat(values, holds)[:n].astype(np.float64, copy=False)


def _hold_lengths(
    n: int, min_hold: int, max_hold: int, g: np.random.Generator
) -> NDArray[np.int64]:
    count = n // min_hold + 1
    return g.integers(min_hold, max_hold + 1, size=count)


def band_limited_uniform(
    n: int,
    *,
    low: float = 0.0,
    high: float = 1.0,
    min_hold: int = 5,
    max_hold: int = 30,
    rng: RngLike = None,
) -> NDArray[np.float64]:
    """The paper's training input: uniformly distributed levels held for random times.

    Each level is drawn uniformly from ``[low, high)`` and held for a number of
    samples drawn uniformly from ``min_hold..max_hold``. The holds limit the
    bandwidth (no change faster than ``min_hold`` samples) while the levels
    stay uniformly distributed over the range, so large and small steps, and
    both directions of travel, all occur.

    Examples
    --------
    >>> u = band_limited_uniform(1000, rng=0)
    >>> u.shape, bool(u.min() >= 0.0), bool(u.max() < 1.0)
    ((1000,), True, True)
    """
    n = _check_n(n)
    _check_range(low, high)
    _check_holds(min_hold, max_hold)
    g = as_generator(rng)
    holds = _hold_lengths(n, min_hold, max_hold, g)
    levels = g.uniform(low, high, size=holds.size)
    return _held(levels, holds, n)


def filtered_uniform(
    n: int,
    *,
    low: float = 0.0,
    high: float = 1.0,
    cutoff: float = 0.1,
    order: int = 4,
    rng: RngLike = None,
) -> NDArray[np.float64]:
    """Low-pass filtered noise with a uniform amplitude distribution.

    White Gaussian noise is passed through a Butterworth low-pass filter of
    the given ``order`` and ``cutoff`` (a fraction of the Nyquist frequency,
    0 < cutoff < 1), normalised to unit variance and mapped through the normal
    distribution function. The smooth, monotonic map keeps the spectrum
    essentially band-limited and makes every value uniformly distributed over
    ``[low, high]``.
    """
    n = _check_n(n)
    _check_range(low, high)
    cut = Interval(float, 0, 1, "neither")
    require(cut.holds(cutoff), "cutoff", "a fraction of Nyquist in (0, 1)", cutoff)
    check(None, "order", order, Interval(int, 1, 10))
    from scipy import signal as _signal
    from scipy import special as _special

    g = as_generator(rng)
    warm = int(np.ceil(20 / cutoff))  # let the filter forget its zero initial state
    sos = _signal.butter(order, cutoff, output="sos")
    x = _signal.sosfilt(sos, g.standard_normal(n + warm))[warm:]
    # unit variance of the filtered noise, from the filter's impulse response
    imp = _signal.sosfilt(sos, np.r_[1.0, np.zeros(warm * 4)])
    z = x / np.sqrt(np.sum(imp**2))
    return low + (high - low) * _special.ndtr(z)


def steps(
    n: int,
    levels: list[float] | NDArray[np.float64],
    *,
    hold: int | None = None,
) -> NDArray[np.float64]:
    """A staircase: each of ``levels`` held for ``hold`` samples (default: equal shares of n).

    Examples
    --------
    >>> steps(6, [0.2, 0.8]).tolist()
    [0.2, 0.2, 0.2, 0.8, 0.8, 0.8]
    """
    n = _check_n(n)
    lv = np.asarray(levels, dtype=np.float64).ravel()
    bad = int(np.count_nonzero(~np.isfinite(lv)))
    shown = "no levels" if lv.size == 0 else f"{bad} NaN or infinite levels"
    require(lv.size > 0 and bad == 0, "levels", "a non-empty list of finite numbers", levels,
            shown=shown)  # fmt: skip
    if hold is None:
        hold = int(np.ceil(n / lv.size))
    check(None, "hold", hold, _POSITIVE_INT)
    out = np.repeat(lv, hold)
    if out.size < n:
        out = np.r_[out, np.full(n - out.size, lv[-1])]
    return out[:n]


def ramp(n: int, start: float = 0.0, stop: float = 1.0) -> NDArray[np.float64]:
    """A straight line from ``start`` to ``stop`` over ``n`` samples (both ends included)."""
    n = _check_n(n)
    check(None, "start", start, FINITE)
    check(None, "stop", stop, FINITE)
    return np.linspace(float(start), float(stop), n)


def multilevel(
    n: int,
    *,
    n_levels: int = 5,
    low: float = 0.0,
    high: float = 1.0,
    min_hold: int = 10,
    max_hold: int = 50,
    rng: RngLike = None,
) -> NDArray[np.float64]:
    """A random multilevel sequence: ``n_levels`` evenly spaced levels, held for random times.

    Consecutive holds always change level, so every hold is a step.
    """
    n = _check_n(n)
    _check_range(low, high)
    _check_holds(min_hold, max_hold)
    check(None, "n_levels", n_levels, Interval(int, 2, None))
    g = as_generator(rng)
    holds = _hold_lengths(n, min_hold, max_hold, g)
    grid = np.linspace(low, high, n_levels)
    idx = np.empty(holds.size, dtype=np.int64)
    idx[0] = g.integers(n_levels)
    # a shift of 1..n_levels-1 modulo n_levels never repeats the previous level
    shifts = g.integers(1, n_levels, size=holds.size - 1)
    idx[1:] = (idx[0] + np.cumsum(shifts)) % n_levels
    return _held(grid[idx], holds, n)


#: The random signals :func:`excitation_signal` makes by name (``simulate --excitation``).
EXCITATIONS = ("band-limited", "filtered", "multilevel")


def excitation_signal(
    kind: str, n: int, *, min_hold: int = 5, max_hold: int = 30, rng: RngLike = None
) -> NDArray[np.float64]:
    """A random input signal of ``n`` samples named by ``kind``, over 0..1.

    Parameters
    ----------
    kind : {"band-limited", "filtered", "multilevel"}
        :func:`band_limited_uniform` (the paper's), :func:`filtered_uniform` with its
        cutoff at ``2 / (min_hold + max_hold)`` of Nyquist (the band the holds give),
        or :func:`multilevel`.
    n : int
        Samples.
    min_hold, max_hold : int
        Shortest and longest hold of a level, samples.
    rng : int, Generator or None
        The random numbers.

    >>> excitation_signal("band-limited", 4, rng=0).shape
    (4,)
    """
    require(kind in EXCITATIONS, "kind", f"one of {', '.join(EXCITATIONS)}", kind)
    if kind == "band-limited":
        return band_limited_uniform(n, min_hold=min_hold, max_hold=max_hold, rng=rng)
    if kind == "filtered":
        return filtered_uniform(n, cutoff=2.0 / (min_hold + max_hold), rng=rng)
    return multilevel(n, min_hold=min_hold, max_hold=max_hold, rng=rng)
