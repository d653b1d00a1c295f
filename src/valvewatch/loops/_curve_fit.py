"""He's curve fitting test: is the oscillating signal triangular or sinusoidal?

He, Wang, Pottmann and Qin, "A curve fitting method for detecting valve stiction in
oscillating control loops", Ind. Eng. Chem. Res. 46 (2007) 4549-4560. A sticking valve
in a self-regulating loop makes the PV square-like and the OP, its integral through the
controller, triangular; in an integrating loop (a level) the PV itself is triangular.
Other oscillations (tuning, disturbances) are closer to sines. Every half cycle between
two zero crossings of the signal (OP, or PV for a level loop; less its straight line,
low-pass filtered well above the oscillation) is fitted with a half sine and with a
triangle (its apex anywhere); the stiction index is ``SI = MSE_sine / (MSE_sine +
MSE_triangle)``: ``SI >= 0.6`` stiction, ``SI <= 0.4`` no stiction, between the two it
cannot tell. A triangle differs from a sine first in its third harmonic: when that lies
above the filter's highest cutoff (fewer than 15 samples a period) it cannot tell.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from ._prepare import LoopSignals
from ._result import CANNOT_TELL, NO_STICTION, STICTION, MethodResult
from ._signals import detrend, lowpass, zero_crossings

__all__ = ["HE_REFERENCE", "he_curve_fit", "sine_triangle_errors"]

HE_REFERENCE = "He, Wang, Pottmann, Qin, Ind. Eng. Chem. Res. 46 (2007) 4549-4560"
STICTION_SI, NO_STICTION_SI = 0.6, 0.4
MIN_HALF_CYCLE = 4  # samples
#: The low-pass filter's highest cutoff, cycles a sample; and the harmonic of the
#: oscillation that must lie below it (a triangle's first beyond the fundamental).
_MAX_CUTOFF, THIRD_HARMONIC = 0.2, 3.0
_APEXES = np.linspace(0.05, 0.95, 19)


def _fit(y: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    bb = float(b @ b)
    if bb <= 0:
        return float(y @ y)
    a = float(y @ b) / bb
    r = y - a * b
    return float(r @ r)


def sine_triangle_errors(y: NDArray[np.float64]) -> tuple[float, float, int]:
    """Summed squared errors of the half-sine and triangle fits over the half cycles of
    ``y`` (zero-mean), and how many half cycles were fitted."""
    z = zero_crossings(y)
    e_sin = e_tri = 0.0
    used = 0
    for z0, z1 in itertools.pairwise(z):
        k = np.arange(int(np.ceil(z0)), int(np.floor(z1)) + 1)
        if k.size < MIN_HALF_CYCLE:
            continue
        t = (k - z0) / (z1 - z0)
        seg = y[k]
        e_sin += _fit(seg, np.sin(np.pi * t))
        e_tri += min(_fit(seg, np.where(t <= ta, t / ta, (1.0 - t) / (1.0 - ta))) for ta in _APEXES)
        used += 1
    return e_sin, e_tri, used


def he_curve_fit(s: LoopSignals) -> MethodResult:
    """He's stiction index on the OP (self-regulating loop) or the PV (level loop)."""
    which = "PV" if s.integrating else "OP"
    x = s.pv if s.integrating else s.op
    period = s.oscillation.period_s
    if period and THIRD_HARMONIC * s.dt / period > _MAX_CUTOFF:
        return MethodResult(
            "he_curve_fit", CANNOT_TELL, None, HE_REFERENCE,
            f"the oscillation has {period / s.dt:.1f} samples a period: its third harmonic, "
            "which tells a triangle from a sine, is above the filter's band",
        )  # fmt: skip
    cutoff = 4.0 * s.dt / period if period else 0.1
    y = lowpass(detrend(x), min(cutoff, _MAX_CUTOFF))
    e_sin, e_tri, used = sine_triangle_errors(y)
    if used < 2 or e_sin + e_tri <= 0:
        return MethodResult("he_curve_fit", CANNOT_TELL, None, HE_REFERENCE,
                            f"the {which} has fewer than two half cycles to fit")  # fmt: skip
    si = e_sin / (e_sin + e_tri)
    verdict = (
        STICTION if si >= STICTION_SI else NO_STICTION if si <= NO_STICTION_SI else CANNOT_TELL
    )
    return MethodResult(
        "he_curve_fit", verdict, si, HE_REFERENCE,
        f"the {which}'s {used} half cycles: stiction index {si:.2f} (triangular 1, sine 0)",
        {"half_cycles": float(used), "stiction_si": STICTION_SI,
         "no_stiction_si": NO_STICTION_SI},
    )  # fmt: skip
