"""Signal pieces the loop methods share: detrending, filtering, correlation, crossings."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "acf",
    "ccf",
    "detrend",
    "lowpass",
    "noise_std",
    "zero_crossings",
]


def detrend(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``x`` less its least-squares straight line."""
    n = x.size
    if n < 2:
        return x - np.mean(x)
    k = np.arange(n, dtype=np.float64)
    k -= k.mean()
    xm = x - x.mean()
    slope = float(k @ xm) / float(k @ k)
    return xm - slope * k


def lowpass(x: NDArray[np.float64], cutoff: float, order: int = 2) -> NDArray[np.float64]:
    """Zero-phase Butterworth low-pass; ``cutoff`` in cycles per sample (< 0.5)."""
    from scipy.signal import butter, sosfiltfilt

    if not 0.0 < cutoff < 0.5:
        return x.copy()
    sos = butter(order, 2.0 * cutoff, output="sos")
    pad = min(3 * (2 * order + 1), x.size - 1)
    return np.asarray(sosfiltfilt(sos, x, padlen=max(pad, 0)), dtype=np.float64)


def acf(x: NDArray[np.float64], max_lag: int) -> NDArray[np.float64]:
    """Autocorrelation (biased estimate, 1 at lag 0) for lags ``0..max_lag``."""
    return ccf(x, x, max_lag)[max_lag:]


def ccf(x: NDArray[np.float64], y: NDArray[np.float64], max_lag: int) -> NDArray[np.float64]:
    """Cross-correlation ``r_xy(tau) = E[x(k) y(k + tau)]`` for ``tau = -max_lag..max_lag``.

    The biased estimate over the common samples, normalised by the standard deviations
    (0 where a signal is constant).
    """
    n = x.size
    xm, ym = x - x.mean(), y - y.mean()
    den = float(np.sqrt((xm @ xm) * (ym @ ym)))
    m = int(min(max_lag, n - 1))
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    fx, fy = np.fft.rfft(xm, nfft), np.fft.rfft(ym, nfft)
    full = np.fft.irfft(np.conj(fx) * fy, nfft)
    r = np.concatenate([full[nfft - m :], full[: m + 1]])
    if den <= 0.0:
        return np.zeros(2 * m + 1)
    return np.asarray(r / den, dtype=np.float64)


def zero_crossings(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where ``x`` changes sign, as fractional sample positions (linear interpolation)."""
    s = np.signbit(x)
    k = np.flatnonzero(s[1:] != s[:-1])
    a, b = x[k], x[k + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(b != a, a / (a - b), 0.0)
    return np.asarray(k + frac, dtype=np.float64)


def noise_std(x: NDArray[np.float64]) -> float:
    """The standard deviation of the white part of ``x``, from its first differences.

    The median absolute first difference (robust to steps and slips) scaled for white
    noise: a difference of white noise has ``sqrt(2)`` times its standard deviation.
    """
    if x.size < 3:
        return 0.0
    d = np.diff(x)
    return float(np.median(np.abs(d - np.median(d))) * 1.4826 / np.sqrt(2.0))
