"""The gamma law's upper tail and its inverse, in numpy (the window thresholds' quantiles).

:class:`~valvewatch.detection.WindowNoise` needs the gamma distribution's survival function
and quantile at every ``detect`` window. scipy's ``gammaincc`` and ``gammaincinv`` would do,
but importing ``scipy.special`` costs about 0.25 CPU-s, most of the start-up of a ``detect``
on a short record. Here the regularized upper incomplete gamma function ``Q(a, x)`` is the
power series of ``P = 1 - Q`` for ``x < a + 1`` and the continued fraction of ``Q`` (modified
Lentz) otherwise, both summed until a term changes the sum by less than the float64
resolution, with the prefactor ``x**a exp(-x) / Gamma(a)`` taken from ``math.lgamma``; the
quantile is Halley's iteration on ``Q(a, x) = q`` from the Wilson-Hilferty approximation.
Both agree with scipy to about 1e-13 relative over the shapes the thresholds meet (tested
against scipy on a grid of shapes 0.5..1e5).
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["gamma_isf", "gamma_sf"]

Array = NDArray[np.float64]
_EPS = np.finfo(np.float64).eps
_TINY = 1e-300
_MAX_TERMS = 100_000


def _log1pmx(t: Array) -> Array:
    """``log(1 + t) - t`` without the cancellation near 0 (its series for ``|t| < 0.5``)."""
    out = np.log1p(t) - t
    small = np.abs(t) < 0.5
    if np.any(small):
        ts = t[small]
        power, total = ts * ts, np.zeros(ts.shape)
        for k in range(2, 80):
            term = power / k
            total = total - term if k % 2 == 0 else total + term
            power = power * ts
        out[small] = total
    return out


def _log_prefactor(a: Array, x: Array) -> Array:
    """``log(x**a exp(-x) / Gamma(a))``; for ``a >= 10`` by Stirling's series around
    ``x = a``, where ``a log x`` and ``log Gamma(a)`` would cancel."""
    lg = np.array([math.lgamma(v) for v in a.ravel()]).reshape(a.shape)
    out = a * np.log(x) - x - lg
    big = a >= 10.0
    if np.any(big):
        ab, xb = a[big], x[big]
        r = 1.0 / (ab * ab)
        stirling = (1.0 / 12 - r * (1.0 / 360 - r * (1.0 / 1260 - r / 1680))) / ab
        out[big] = ab * _log1pmx((xb - ab) / ab) + 0.5 * np.log(ab / (2 * math.pi)) - stirling
    return out


def _series_p(a: Array, x: Array) -> Array:
    """``P(a, x)`` by its power series (for ``x < a + 1``)."""
    term = 1.0 / a
    total = term.copy()
    ap = a.copy()
    for _ in range(_MAX_TERMS):
        ap = ap + 1.0
        term = term * x / ap
        total = total + term
        if not np.any(np.abs(term) > np.abs(total) * _EPS):
            break
    return np.exp(_log_prefactor(a, x)) * total


def _fraction_q(a: Array, x: Array) -> Array:
    """``Q(a, x)`` by its continued fraction, modified Lentz (for ``x >= a + 1``)."""
    b = x + 1.0 - a
    c = np.full(a.shape, 1.0 / _TINY)
    d = 1.0 / b
    h = d.copy()
    for i in range(1, _MAX_TERMS):
        an = -i * (i - a)
        b = b + 2.0
        d = an * d + b
        d = np.where(np.abs(d) < _TINY, _TINY, d)
        c = b + an / c
        c = np.where(np.abs(c) < _TINY, _TINY, c)
        d = 1.0 / d
        delta = d * c
        h = h * delta
        if not np.any(np.abs(delta - 1.0) > 2.0 * _EPS):
            break
    return np.exp(_log_prefactor(a, x)) * h


def gamma_sf(a: ArrayLike, x: ArrayLike) -> Array:
    """``Q(a, x)``, the survival function at ``x`` of the gamma law of shape ``a`` (scale 1).

    Parameters
    ----------
    a : array_like
        Shapes, > 0.
    x : array_like
        Points, >= 0 (broadcast with ``a``).
    """
    aa, xx = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = np.ones(aa.shape)
    pos = xx > 0
    low = pos & (xx < aa + 1.0)
    high = pos & ~low
    if np.any(low):
        out[low] = 1.0 - _series_p(aa[low], xx[low])
    if np.any(high):
        out[high] = _fraction_q(aa[high], xx[high])
    return out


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
    z = NormalDist().inv_cdf(1.0 - q)
    x = aa * np.maximum(1.0 - 1.0 / (9.0 * aa) + z / (3.0 * np.sqrt(aa)), 0.1) ** 3
    for _ in range(100):
        f = np.exp(_log_prefactor(aa, x)) / x  # the density at x
        step = (gamma_sf(aa, x) - q) / f  # Newton on Q(a, x) = q ...
        step = step / np.maximum(1.0 + 0.5 * step * ((aa - 1.0) / x - 1.0), 0.5)  # ... Halley
        nxt = np.where(x + step > 0, x + step, 0.5 * x)
        done = np.abs(nxt - x) <= 4.0 * _EPS * nxt
        x = nxt
        if np.all(done):
            break
    return x
