"""Horch's stiction tests: the OP-PV cross-correlation, and its variant for level loops.

Horch, "A simple method for detection of stiction in control loops", Control
Engineering Practice 7 (1999) 1221-1231. In a self-regulating loop whose valve sticks,
the PV is square-like and the OP, which integrates the error, triangular: the two are a
quarter period apart and the cross-correlation of OP and PV is an odd function of the
lag (zero at lag 0). A loop that oscillates for another reason (aggressive tuning, an
outside disturbance) has OP and PV in or against phase: an even function. The phase is
read from the zero crossings of the cross-correlation nearest lag 0, ``tau_l`` before
and ``tau_r`` after: ``phi = |tau_r - tau_l| / (tau_r + tau_l)`` is 0 for an even and 1
for an odd function (the phase over 90 degrees). ``phi >= 2/3`` is stiction,
``phi <= 1/3`` no stiction, and between the two it cannot tell.

For an integrating process (a level) the PV of a sticking valve is triangular (the
stuck valve holds the flow, so the level ramps) and the test of Horch, "Condition
monitoring of control loops", PhD thesis, KTH Stockholm (2000), looks at the
distribution of the PV's second difference (low-pass filtered at ten times the
oscillation's frequency, keeping the corners and losing the noise): a triangle's second
difference is zero but at its corners (a peaked, Gaussian-like distribution), a sine's
is a sine (two humps, a "camel"). The statistic is the separation ``a / sigma`` of the
best fitting symmetric pair of Gaussians ``N(+-a, s)`` (with ``a^2 + s^2 = sigma^2``; 0
unless the pair fits significantly better than one Gaussian): below 0.5 is one hump
(stiction), above 0.8 a camel (no stiction). With fewer than 12 samples a period the
oscillation's third harmonic lies above the filter's highest cutoff and the test cannot
tell.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._prepare import LoopSignals
from ._result import CANNOT_TELL, NO_STICTION, STICTION, MethodResult
from ._signals import ccf, detrend, lowpass

__all__ = ["HORCH_REFERENCE", "camel_separation", "horch_phase", "horch_test"]

HORCH_REFERENCE = "Horch, Control Engineering Practice 7 (1999) 1221-1231"
_THESIS = "Horch, PhD thesis, KTH Stockholm (2000)"
ODD, EVEN = 2.0 / 3.0, 1.0 / 3.0
ONE_HUMP, CAMEL = 0.5, 0.8
#: The level test's low-pass filter's highest cutoff, cycles a sample.
_MAX_CUTOFF = 0.25
_CHI2_95_1 = 3.841458820694124


def horch_phase(op: NDArray[np.float64], pv: NDArray[np.float64]) -> tuple[float, float, float]:
    """The phase ``phi`` (0 even .. 1 odd) of the OP-PV cross-correlation and its crossings.

    Returns ``(phi, tau_l, tau_r)`` in samples; ``phi`` is NaN when the correlation has no
    zero crossing on one side within half the record.
    """
    x, y = detrend(op), detrend(pv)
    m = x.size // 2
    r = ccf(x, y, m)
    lags = np.arange(-m, m + 1, dtype=np.float64)
    s = np.signbit(r)
    k = np.flatnonzero(s[1:] != s[:-1])
    if k.size == 0:
        return float("nan"), float("nan"), float("nan")
    a, b = r[k], r[k + 1]
    z = lags[k] + a / (a - b)
    right, left = z[z >= 0], z[z < 0]
    if right.size == 0 or left.size == 0:
        return float("nan"), float("nan"), float("nan")
    tau_r, tau_l = float(right[0]), float(-left[-1])
    return abs(tau_r - tau_l) / (tau_r + tau_l), tau_l, tau_r


def camel_separation(x: NDArray[np.float64]) -> float:
    """``a / sigma`` of the symmetric two-Gaussian fit ``0.5 N(-a, s) + 0.5 N(a, s)`` (ML);
    0 when the pair is not significantly better than one Gaussian (a likelihood ratio
    below ``chi2_0.95(1)``)."""
    x = x - np.mean(x)
    sd = float(np.std(x))
    if sd <= 0:
        return float("nan")
    z = x / sd
    a = np.linspace(0.0, 0.995, 200)
    s2 = 1.0 - a * a
    # log-likelihood of each separation, without the constant
    e = -((z[None, :] - a[:, None]) ** 2) / (2 * s2[:, None])
    f = -((z[None, :] + a[:, None]) ** 2) / (2 * s2[:, None])
    ll = np.sum(np.logaddexp(e, f), axis=1) - 0.5 * z.size * np.log(s2)
    k = int(np.argmax(ll))
    return float(a[k]) if 2.0 * (ll[k] - ll[0]) > _CHI2_95_1 else 0.0


def _self_regulating(s: LoopSignals) -> MethodResult:
    phi, tau_l, tau_r = horch_phase(s.op, s.pv)
    if not np.isfinite(phi):
        why = "the OP-PV cross-correlation has no zero crossing on one side"
        return MethodResult("horch", CANNOT_TELL, None, HORCH_REFERENCE, why)
    verdict = STICTION if phi >= ODD else NO_STICTION if phi <= EVEN else CANNOT_TELL
    return MethodResult(
        "horch", verdict, phi, HORCH_REFERENCE,
        f"phase of the OP-PV cross-correlation {90 * phi:.0f} degrees (odd 90, even 0)",
        {"tau_left_s": tau_l * s.dt, "tau_right_s": tau_r * s.dt, "odd": ODD, "even": EVEN},
    )  # fmt: skip


def _integrating(s: LoopSignals) -> MethodResult:
    period = s.oscillation.period_s
    if period and 3.0 * s.dt / period > _MAX_CUTOFF:
        why = (f"level loop: the oscillation has {period / s.dt:.1f} samples a period, too few "
               "for its third harmonic (a triangle's corners) to pass the filter")  # fmt: skip
        return MethodResult("horch", CANNOT_TELL, None, _THESIS, why)
    cutoff = 10.0 * s.dt / period if period else 0.1
    d2 = np.diff(lowpass(detrend(s.pv), min(cutoff, _MAX_CUTOFF)), 2)
    sep = camel_separation(d2)
    if not np.isfinite(sep):
        return MethodResult("horch", CANNOT_TELL, None, _THESIS, "the PV does not move")
    verdict = STICTION if sep < ONE_HUMP else NO_STICTION if sep > CAMEL else CANNOT_TELL
    return MethodResult(
        "horch", verdict, sep, _THESIS,
        f"level loop: the PV's second difference has humps {sep:.2f} sigma apart "
        "(one hump: stiction; a camel: none)",
        {"one_hump": ONE_HUMP, "camel": CAMEL},
    )  # fmt: skip


def horch_test(s: LoopSignals) -> MethodResult:
    """Horch's test: the cross-correlation for a self-regulating loop, the PV's second
    difference for an integrating one."""
    return _integrating(s) if s.integrating else _self_regulating(s)
