"""The gamma law's upper tail and its inverse, in plain Python (the window thresholds' quantiles).

:class:`~valvewatch.detection.WindowNoise` needs the gamma distribution's survival function
and quantile at every ``detect`` window. scipy's ``gammaincc`` and ``gammaincinv`` would do,
but importing ``scipy.special`` costs about 0.25 CPU-s, most of the start-up of a ``detect``
on a short record. Here the regularized upper incomplete gamma function ``Q(a, x)`` is the
power series of ``P = 1 - Q`` for ``x < a + 1`` and the continued fraction of ``Q`` (modified
Lentz) otherwise, each summed until a term changes the result by less than the float64
resolution, with the prefactor ``x**a exp(-x) / Gamma(a)`` from Stirling's series around
``x = a`` for ``a >= 10`` (where ``a log x`` and ``log Gamma(a)`` would cancel) and from
``math.lgamma`` below; the quantile is Halley's iteration on ``Q(a, x) = q`` from the
Wilson-Hilferty approximation. Both agree with scipy to about 1e-12 relative over the
shapes the thresholds meet (tested against scipy on shapes 0.5..1e5). One value at a time
in Python floats: a window's few hundred terms cost less than numpy's per-call overhead.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["gamma_isf", "gamma_sf"]

Array = NDArray[np.float64]
_EPS = 2.220446049250313e-16  # float64 resolution
_TINY = 1e-300
_MAX_TERMS = 1_000_000


def _log1pmx(t: float) -> float:
    """``log(1 + t) - t`` without the cancellation near 0 (its series for ``|t| < 0.5``)."""
    if abs(t) >= 0.5:
        return math.log1p(t) - t
    power, total = t * t, 0.0
    for k in range(2, 80):
        total += -power / k if k % 2 == 0 else power / k
        power *= t
    return total


def _log_prefactor(a: float, x: float) -> float:
    """``log(x**a exp(-x) / Gamma(a))``."""
    if a < 10.0:
        return a * math.log(x) - x - math.lgamma(a)
    r = 1.0 / (a * a)
    stirling = (1.0 / 12 - r * (1.0 / 360 - r * (1.0 / 1260 - r / 1680))) / a
    return a * _log1pmx((x - a) / a) + 0.5 * math.log(a / (2 * math.pi)) - stirling


def _sf(a: float, x: float) -> float:
    """``Q(a, x)`` for one shape and point."""
    if not x > 0.0:
        return 1.0
    if x < a + 1.0:  # the series of P
        term = total = 1.0 / a
        ap = a
        for _ in range(_MAX_TERMS):
            ap += 1.0
            term *= x / ap
            total += term
            if abs(term) <= abs(total) * _EPS:
                break
        return 1.0 - math.exp(_log_prefactor(a, x)) * total
    b = x + 1.0 - a  # the continued fraction of Q, modified Lentz
    c, d = 1.0 / _TINY, 1.0 / b
    h = d
    for i in range(1, _MAX_TERMS):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = _TINY if abs(d) < _TINY else d
        c = b + an / c
        c = _TINY if abs(c) < _TINY else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) <= 2.0 * _EPS:
            break
    return math.exp(_log_prefactor(a, x)) * h


def _normal_isf(q: float) -> float:
    """Roughly the standard normal's upper ``q`` quantile (Abramowitz and Stegun 26.2.23,
    error < 5e-4): a start for :func:`_isf`, which converges from it."""
    t = math.sqrt(-2.0 * math.log(min(q, 1.0 - q)))
    z = t - (2.515517 + t * (0.802853 + t * 0.010328)) / (
        1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308))
    )
    return z if q <= 0.5 else -z


def _isf(a: float, q: float, z: float) -> float:
    """The ``x`` with ``Q(a, x) = q``, from the normal quantile ``z`` of ``1 - q``."""
    x = a * max(1.0 - 1.0 / (9.0 * a) + z / (3.0 * math.sqrt(a)), 0.1) ** 3
    for _ in range(100):
        density = math.exp(_log_prefactor(a, x)) / x
        step = (_sf(a, x) - q) / density  # Newton on Q(a, x) = q ...
        step /= max(1.0 + 0.5 * step * ((a - 1.0) / x - 1.0), 0.5)  # ... with Halley's term
        nxt = x + step if x + step > 0.0 else 0.5 * x
        if abs(nxt - x) <= 4.0 * _EPS * nxt:
            return nxt
        x = nxt
    return x


def gamma_sf(a: ArrayLike, x: ArrayLike) -> Array:
    """``Q(a, x)``, the survival function at ``x`` of the gamma law of shape ``a`` (scale 1).

    Parameters
    ----------
    a : array_like
        Shapes, > 0.
    x : array_like
        Points (broadcast with ``a``); 1 at and below 0.
    """
    aa, xx = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = [_sf(ai, xi) for ai, xi in zip(aa.ravel().tolist(), xx.ravel().tolist(), strict=True)]
    return np.array(out, dtype=np.float64).reshape(aa.shape)


def gamma_isf(a: ArrayLike, q: float) -> Array:
    """The ``x`` with ``Q(a, x) = q``: the gamma law's ``1 - q`` quantile, per shape ``a``.

    Parameters
    ----------
    a : array_like
        Shapes, > 0.
    q : float
        Upper-tail probability, in (0, 1).
    """
    aa = np.asarray(a, dtype=np.float64)
    z = _normal_isf(float(q))
    out = [_isf(ai, float(q), z) for ai in aa.ravel().tolist()]
    return np.array(out, dtype=np.float64).reshape(aa.shape)
