"""Rates with confidence intervals, and ROC curves."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError

__all__ = ["Rate", "RocCurve", "rate", "roc_curve", "wilson_interval"]


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    successes : int
        Number of successes, ``0 <= successes <= n``.
    n : int
        Number of trials, >= 1.
    confidence : float
        Coverage of the interval (default 0.95).

    Returns
    -------
    (low, high) : tuple of float
        Interval for the proportion, inside [0, 1].

    Examples
    --------
    >>> lo, hi = wilson_interval(99, 100)
    >>> round(lo, 4), round(hi, 4)
    (0.9455, 0.9982)
    """
    if not (isinstance(n, int | np.integer) and n >= 1):
        raise ParameterError(f"The 'n' parameter must be a positive integer. Got {n!r}.")
    if not (isinstance(successes, int | np.integer) and 0 <= successes <= n):
        raise ParameterError(
            f"The 'successes' parameter must be an integer in 0..n ({n}). Got {successes!r}."
        )
    if not 0 < confidence < 1:
        raise ParameterError(f"The 'confidence' parameter must be in (0, 1). Got {confidence!r}.")
    from scipy import special

    z = float(special.ndtri(0.5 + confidence / 2))
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class Rate:
    """A proportion with its 95 % Wilson interval."""

    successes: int
    n: int
    value: float
    low: float
    high: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "successes": self.successes,
            "n": self.n,
            "rate": self.value,
            "interval": [self.low, self.high],
        }

    def percent(self) -> str:
        """E.g. ``'99.6 % (99.0-99.8)'``."""
        return f"{100 * self.value:.1f} % ({100 * self.low:.1f}-{100 * self.high:.1f})"


def rate(hits: ArrayLike, confidence: float = 0.95) -> Rate:
    """Proportion of True in ``hits`` with its Wilson interval."""
    h = np.asarray(hits, dtype=bool).ravel()
    k, n = int(h.sum()), int(h.size)
    lo, hi = wilson_interval(k, n, confidence)
    return Rate(k, n, k / n, lo, hi)


@dataclass(frozen=True, eq=False)
class RocCurve:
    """False-alarm rate against detection rate as the threshold sweeps all scores."""

    false_alarm_rate: NDArray[np.float64]
    detection_rate: NDArray[np.float64]
    thresholds: NDArray[np.float64]

    @property
    def auc(self) -> float:
        """Area under the curve (probability a faulty score beats a healthy one)."""
        return float(np.trapezoid(self.detection_rate, self.false_alarm_rate))


def roc_curve(healthy_scores: ArrayLike, faulty_scores: ArrayLike) -> RocCurve:
    """ROC of a score (larger = faulty) from healthy and faulty windows.

    A window is faulty when its score is above the threshold; the curve runs from
    (0, 0) (threshold above every score) to (1, 1).
    """
    h = np.asarray(healthy_scores, dtype=np.float64).ravel()
    f = np.asarray(faulty_scores, dtype=np.float64).ravel()
    if h.size == 0 or f.size == 0:
        raise ParameterError("A ROC curve needs at least one healthy and one faulty score.")
    thr = np.unique(np.r_[h, f])[::-1]
    hs, fs = np.sort(h), np.sort(f)
    far = np.r_[0.0, (h.size - np.searchsorted(hs, thr, side="left")) / h.size]
    det = np.r_[0.0, (f.size - np.searchsorted(fs, thr, side="left")) / f.size]
    return RocCurve(far, det, np.r_[np.inf, thr])
