"""Whether a loop oscillates: Thornhill's regularity of the autocorrelation's zero crossings.

Thornhill, Huang and Zhang, "Detection of multiple oscillations in control loops",
Journal of Process Control 13 (2003) 91-100: the zero crossings of the autocorrelation
function of an oscillating signal are evenly spaced, half a period apart. From the
intervals between every second crossing (one period each), the period is their mean
and the regularity ``r = mean / (3 std)``; ``r > 1`` is a regular oscillation (a period
known to within a third, three standard deviations). White noise or a drift gives
crossings that are not evenly spaced. The signal judged is the control error
``SP - PV`` (the PV when the record has no setpoint), less its straight line.

Whether an oscillation is the loop's own or comes from outside is judged across loops
given together: two loops whose power spectra are alike (the power spectral correlation
index of Tangirala, Shah and Thornhill, "PSCMAP: A new tool for plant-wide oscillation
detection", Journal of Process Control 15 (2005) 931-941, at least ``0.8``) and whose
periods agree within 10 % share one oscillation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._signals import acf, detrend, zero_crossings

__all__ = [
    "MIN_PERIODS",
    "MIN_REGULARITY",
    "Oscillation",
    "loop_error",
    "oscillation",
    "psci",
    "shared_oscillations",
]

#: Thornhill's threshold on the regularity.
MIN_REGULARITY = 1.0
#: Periods of the autocorrelation needed for a regularity (its crossings at lags up to half
#: the record); fewer is too short a record to tell.
MIN_PERIODS = 3
#: At most this many crossings are used (Thornhill uses the first ten or so: the later
#: lags of a finite record's autocorrelation are noisier).
MAX_CROSSINGS = 13
#: Power spectral correlation index and relative period difference of a shared oscillation.
SHARED_PSCI = 0.8
SHARED_PERIOD = 0.1


@dataclass(frozen=True)
class Oscillation:
    """Whether a signal oscillates, and how.

    Attributes
    ----------
    present : bool
        A regular oscillation (regularity above :data:`MIN_REGULARITY`).
    period_s : float or None
        Mean period from the autocorrelation's zero crossings, s (None with too few).
    regularity : float or None
        Thornhill's ``r``; None when the record holds fewer than :data:`MIN_PERIODS`
        periods of the autocorrelation.
    periods : int
        How many periods the regularity was computed from.
    amplitude : float
        Half the peak-to-peak swing of the signal, ``sqrt(2)`` times its standard
        deviation after detrending (the amplitude of a sine of that variance).
    signal : str
        ``"error"`` (SP - PV) or ``"pv"``.
    """

    present: bool
    period_s: float | None
    regularity: float | None
    periods: int
    amplitude: float
    signal: str

    def to_dict(self) -> dict[str, object]:
        return {
            "present": self.present,
            "period_s": self.period_s,
            "regularity": self.regularity,
            "periods": self.periods,
            "amplitude": self.amplitude,
            "signal": self.signal,
        }


def oscillation(x: NDArray[np.float64], dt: float, signal: str = "pv") -> Oscillation:
    """Thornhill's ACF test of one signal sampled at ``dt`` seconds.

    Examples
    --------
    >>> import numpy as np
    >>> k = np.arange(600)
    >>> o = oscillation(np.sin(2 * np.pi * k / 50), dt=10.0)
    >>> o.present, round(o.period_s), o.regularity > 10
    (True, 500, True)
    >>> oscillation(np.random.default_rng(0).normal(size=600), dt=10.0).present
    False
    """
    x = detrend(np.asarray(x, dtype=np.float64))
    amp = float(np.sqrt(2.0) * np.std(x))
    n = x.size
    if n < 8 or not np.any(x != 0.0):
        return Oscillation(False, None, None, 0, amp, signal)
    r = acf(x, n // 2)
    z = zero_crossings(r)[:MAX_CROSSINGS]
    periods = z[2:] - z[:-2] if z.size >= 3 else np.zeros(0)
    if periods.size == 0:
        return Oscillation(False, None, None, 0, amp, signal)
    period = float(np.mean(periods)) * dt
    if periods.size < MIN_PERIODS:
        return Oscillation(False, period, None, int(periods.size), amp, signal)
    sd = float(np.std(periods, ddof=1))
    reg = float(np.mean(periods) / (3.0 * sd)) if sd > 0 else float("inf")
    reg = min(reg, 1000.0)
    return Oscillation(reg > MIN_REGULARITY, period, reg, int(periods.size), amp, signal)


def loop_error(
    pv: NDArray[np.float64], sp: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], str]:
    """The signal a loop's oscillation is judged on: ``SP - PV``, or the PV without a SP."""
    if sp is None or not np.any(sp != sp[0]):
        return pv, "pv"
    return sp - pv, "error"


def psci(x: NDArray[np.float64], dt_x: float, y: NDArray[np.float64], dt_y: float) -> float:
    """Power spectral correlation index of two signals (1: the same spectral shape).

    Welch spectra on one frequency axis (the common band, in Hz), each normalised to unit
    total power; the index is their inner product over the product of their norms.
    """
    return _spectral_index(_spectrum(x, dt_x), _spectrum(y, dt_y))


def _spectrum(v: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], ...]:
    """The Welch spectrum of ``v`` (frequencies in Hz, power normalised to sum 1)."""
    from scipy.signal import welch

    v = detrend(v)
    f, p = welch(v, fs=1.0 / dt, nperseg=min(256, v.size), detrend=False)
    return f, p / max(float(p.sum()), 1e-300)


def _spectral_index(
    sx: tuple[NDArray[np.float64], ...], sy: tuple[NDArray[np.float64], ...]
) -> float:
    """:func:`psci` of two spectra of :func:`_spectrum`."""
    (fx, px), (fy, py) = sx, sy
    top = min(fx[-1], fy[-1])
    grid = fx[fx <= top] if fx.size >= fy.size else fy[fy <= top]
    a, b = np.interp(grid, fx, px), np.interp(grid, fy, py)
    den = float(np.sqrt((a @ a) * (b @ b)))
    return float(a @ b) / den if den > 0 else 0.0


def shared_oscillations(
    signals: Sequence[tuple[NDArray[np.float64], float, Oscillation]],
) -> list[list[tuple[int, float]]]:
    """For each of several loops' signals, the others that share its oscillation.

    Parameters
    ----------
    signals : sequence of (signal, dt, Oscillation)
        Each loop's judged signal, its sample time and its :func:`oscillation`.

    Returns
    -------
    list of list of (int, float)
        Per loop, the indices of the loops sharing its oscillation and their index.
    """
    out: list[list[tuple[int, float]]] = [[] for _ in signals]
    spectra: dict[int, tuple[NDArray[np.float64], ...]] = {}  # each loop's once, when needed

    def spectrum(k: int) -> tuple[NDArray[np.float64], ...]:
        if k not in spectra:
            spectra[k] = _spectrum(signals[k][0], signals[k][1])
        return spectra[k]

    for i, (_, _, oi) in enumerate(signals):
        for j in range(i + 1, len(signals)):
            oj = signals[j][2]
            if not (oi.present and oj.present and oi.period_s and oj.period_s):
                continue
            if abs(oi.period_s - oj.period_s) > SHARED_PERIOD * max(oi.period_s, oj.period_s):
                continue
            index = _spectral_index(spectrum(i), spectrum(j))
            if index >= SHARED_PSCI:
                out[i].append((j, index))
                out[j].append((i, index))
    return out
