"""Input signals that excite a valve: the paper's band-limited uniform noise and friends.

All functions are pure: ``(n, ..., rng) -> ndarray of shape (n,)``, values in
the normalised input range (0..1 spans 20..100 kPa for the paper's valve).
The same arguments and seed always give the same signal.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._errors import ParameterError
from ._rng import RngLike, as_generator

__all__ = [
    "band_limited_uniform",
    "filtered_uniform",
    "multilevel",
    "ramp",
    "steps",
]


def _check_n(n: int) -> int:
    if not (isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= 1):
        raise ParameterError(f"The 'n' parameter must be a positive integer. Got {n!r}.")
    return int(n)


def _check_range(low: float, high: float) -> None:
    if not (np.isfinite(low) and np.isfinite(high) and high > low):
        raise ParameterError(
            f"The 'low' and 'high' parameters must be finite with high > low. "
            f"Got low={low!r}, high={high!r}."
        )


def _check_holds(min_hold: int, max_hold: int) -> None:
    ok = (
        isinstance(min_hold, int | np.integer)
        and isinstance(max_hold, int | np.integer)
        and 1 <= min_hold <= max_hold
    )
    if not ok:
        raise ParameterError(
            "The 'min_hold' and 'max_hold' parameters must be integers with "
            f"1 <= min_hold <= max_hold. Got min_hold={min_hold!r}, max_hold={max_hold!r}."
        )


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
    if not (0 < cutoff < 1):
        raise ParameterError(
            f"The 'cutoff' parameter must be a fraction of Nyquist in (0, 1). Got {cutoff!r}."
        )
    if not (isinstance(order, int) and 1 <= order <= 10):
        raise ParameterError(f"The 'order' parameter must be an integer 1..10. Got {order!r}.")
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
    if lv.size == 0 or not np.all(np.isfinite(lv)):
        raise ParameterError("The 'levels' parameter must be a non-empty list of finite numbers.")
    if hold is None:
        hold = int(np.ceil(n / lv.size))
    if not (isinstance(hold, int) and hold >= 1):
        raise ParameterError(f"The 'hold' parameter must be a positive integer. Got {hold!r}.")
    out = np.repeat(lv, hold)
    if out.size < n:
        out = np.r_[out, np.full(n - out.size, lv[-1])]
    return out[:n]


def ramp(n: int, start: float = 0.0, stop: float = 1.0) -> NDArray[np.float64]:
    """A straight line from ``start`` to ``stop`` over ``n`` samples (both ends included)."""
    n = _check_n(n)
    if not (np.isfinite(start) and np.isfinite(stop)):
        raise ParameterError("The 'start' and 'stop' parameters must be finite.")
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
    if not (isinstance(n_levels, int) and n_levels >= 2):
        raise ParameterError(
            f"The 'n_levels' parameter must be an integer of at least 2. Got {n_levels!r}."
        )
    g = as_generator(rng)
    holds = _hold_lengths(n, min_hold, max_hold, g)
    grid = np.linspace(low, high, n_levels)
    idx = np.empty(holds.size, dtype=np.int64)
    idx[0] = g.integers(n_levels)
    # a shift of 1..n_levels-1 modulo n_levels never repeats the previous level
    shifts = g.integers(1, n_levels, size=holds.size - 1)
    idx[1:] = (idx[0] + np.cumsum(shifts)) % n_levels
    return _held(grid[idx], holds, n)
