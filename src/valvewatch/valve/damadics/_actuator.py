"""The positioner, pneumatic chamber and servomotor blocks of the DAMADICS kernel.

Each function is one block (or one group of Simulink blocks) of DABLib's ``CoreAct+``,
evaluated once per internal step on scalars; the step itself is put together by
:func:`valvewatch.valve.damadics._model.run`. Fault elements ``f`` are indexed from 0
(``f[0]`` is f1).

numba's cache of the functions in other modules that call these does not notice edits
here: after changing this file, delete the package's ``__pycache__`` (see ``_model``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from ._lookup import clip, interp
from ._params import GRAVITY

__all__ = [
    "active_faults",
    "air_flow",
    "controller",
    "cv_input",
    "ep_transducer",
    "external_faults",
    "fault",
    "lerp",
    "position_feedback",
    "rk4",
    "static_force",
    "stem_position",
    "velocity_reset",
]

# E/P transducer characteristic (CVI -> CVP).
_EP_X = np.array([-1.00, -0.94, -0.54, 0.46, 0.86, 1.00])
_EP_Y = np.array([-0.55, -0.55, -0.02, 0.02, 1.00, 1.00])


# --- inputs and faults ---------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def lerp(a0: float, a1: float, w: float) -> float:
    """Linear interpolation from ``a0`` (``w = 0``) towards ``a1`` (``w = 1``)."""
    return a0 + w * (a1 - a0)


@numba.njit(cache=True)
def active_faults(fval: NDArray[np.float64]) -> tuple[NDArray[np.int64], int]:
    """Indices of the non-zero fault elements (first ``nact`` entries) and their number."""
    active = np.empty(fval.shape[0], np.int64)
    nact = 0
    for j in range(fval.shape[0]):
        if fval[j] != 0.0:
            active[nact] = j
            nact += 1
    return active, nact


@numba.njit(cache=True, inline="always")
def fault(
    t: float, val: NDArray[np.float64], start: NDArray[np.float64],
    ramp: NDArray[np.float64], stop: NDArray[np.float64], j: int,
) -> float:  # fmt: skip
    """Fault element ``j`` at time ``t`` (s): FGen's step or ramp between start and stop."""
    v = val[j]
    if v == 0.0 or t < start[j] or t >= stop[j]:
        return 0.0
    r = ramp[j]
    if r <= 0.0:
        return v
    fr = (t - start[j]) / r
    return v if fr >= 1.0 else v * fr


@numba.njit(cache=True, inline="always")
def external_faults(
    t1: float, p1: float, p2: float, pz: float, f7: float, f16: float, f17: float
) -> tuple[float, float, float, float]:
    """T1 (degC), P1, P2 and the supply Pz (Pa) after faults f7, f17 and f16."""
    t1f = clip(t1, 0.0, 200.0)
    if f7 > 0.0:
        t1f = clip(t1f + 200.0 + 100.0 * clip(f7, 0.0, 1.0), 0.0, 300.0)
    f17 = clip(f17, -1.0, 1.0)
    if f17 > 0.0:
        p1f = clip(p1, 0.0, 4e6)
        p2f = clip(p2 * (1.0 - f17), 0.0, 4e6)
    else:
        p1f = clip(p1 * (1.0 + f17), 0.0, 4e6)
        p2f = clip(p2, 0.0, 4e6)
    return t1f, p1f, p2f, pz * (1.0 - clip(f16, 0.0, 1.0))


@numba.njit(cache=True, inline="always")
def cv_input(cv: float, noisy: bool, noise: float, t: float) -> float:
    """CV through its transducer: 0..1, plus the white noise and the 50 Hz hum when noisy.

    Returned as the input of the set-point lags (which limit it to 1.024).
    """
    cvin = clip(cv, 0.0, 1.0)
    if noisy:
        cvin = clip(cvin + noise + 0.0025 * math.sin(2 * math.pi * 50 * t), 0.0, 1.0)
    return cvin if cvin < 1.024 else 1.024


# --- servomotor: travel bounds, friction dead band ------------------------------------------


@numba.njit(cache=True, inline="always")
def _backlash(
    u: float, width: float, u_prev: float, rising: float, y_prev: float
) -> tuple[float, float]:
    """Simulink's Backlash block: the output and the direction memory (1 rising, 0 falling).

    The output follows ``u`` at ``width / 2`` behind it in the direction of motion and holds
    ``y_prev`` inside the dead band; ``u_prev`` is the input of the previous step.
    """
    dx = u - u_prev
    if dx > 0.0:
        rising = 1.0
    elif dx < 0.0:
        rising = 0.0
    if rising > 0.5:
        y = u - 0.5 * width
        if y_prev > y:
            y = y_prev
    else:
        y = u + 0.5 * width
        if y_prev < y:
            y = y_prev
    return y, rising


@numba.njit(cache=True, inline="always")
def stem_position(
    xr: float, xprev: float, stroke: float, hyst: float, f1: float, f2: float, f3: float,
    f4: float, f8: float, xi: float, rising: float, y_prev: float,
) -> tuple[float, bool, bool, float, float]:  # fmt: skip
    """Stem position behind the friction dead band and within the travel bounds.

    Parameters
    ----------
    xr : float
        Rod position of the force balance, m.
    xprev : float
        Stem position of the previous step, m.
    stroke, hyst : float
        Stroke (m) and friction dead band (fraction of the stroke).
    f1, f2, f3, f4, f8 : float
        Fault elements now (f1, f2, f3 move the upper bound; f4, f8 widen the dead band).
    xi, rising, y_prev : float
        The dead band's input, direction and output of the previous step.

    Returns
    -------
    x : float
        Stem position, m, 0..Hb.
    at_low, at_high : bool
        The stem rests on the lower (previous step) or the upper travel bound.
    rising, y : float
        The dead band's direction and output, for the next step (its input is ``xr``).
    """
    hb = stroke * (1.0 - 0.2 * clip(f2, -1.0, 1.0))
    hb = clip(hb, 0.0, stroke) * (1.0 - clip(f1, 0.0, 1.0))
    hb = clip(hb, 0.0, stroke) * (1.0 + 0.1 * clip(f3, -1.0, 1.0))
    if hb < 0.0:
        hb = 0.0
    db = clip(stroke * (hyst + clip(f4, -1.0, 1.0)), 0.0, stroke)
    f8 = clip(f8, 0.0, 1.0)
    if f8 > 0.0:
        db = clip(db * (1.0 + 0.5 * f8 * (1.0 - xprev / stroke)), 0.0, stroke)
    y, rising = _backlash(xr, db, xi, rising, y_prev)
    xpos = y if y > 0.0 else 0.0
    at_high = hb <= xpos
    x = hb if at_high else xpos
    return x, xprev <= 0.0, at_high, rising, y


# --- positioner: position sensor and feedback, P controller, E/P transducer ----------------


@numba.njit(cache=True, inline="always")
def position_feedback(
    x: float, stroke: float, f13: float, f15: float, xi: float, rising: float, y_prev: float
) -> tuple[float, float, float, float, float]:
    """The position sensor X' (f13) and the positioner's potentiometer feedback PV (f15).

    Returns the measured position (fraction of the stroke, before noise), PV, and the
    feedback backlash's input, direction and output for the next step.
    """
    xs = clip(x, -0.25 * stroke, 1.25 * stroke) * (1.0 + 1.25 * clip(f13, -1.0, 1.0))
    xfb = clip(xs, -0.25 * stroke, 1.25 * stroke)
    xmeas = clip(xs, 0.0, stroke) / stroke
    sig = clip(xfb, -0.01, 0.05)
    y, rising = _backlash(sig, stroke * clip(f15, 0.0, 1.0), xi, rising, y_prev)
    pv = 0.5 + math.asin((y - 0.5 * stroke) / stroke) * (180.0 / math.pi) / 60.0
    return xmeas, clip(pv, -2.0, 2.0), sig, rising, y


@numba.njit(cache=True, inline="always")
def controller(
    phase: int, nper: int, cvi: float, kp: float, setpoint: float, pv: float
) -> tuple[float, int]:
    """The digital P controller, updated every ``nper`` steps and held in between.

    Returns the controller output CVI (-1..1) and the phase of the next step.
    """
    if phase == 0:
        cvi = clip(clip(kp * (clip(setpoint, -128.0, 127.0) - pv), -128.0, 127.0), -1.0, 1.0)
    phase += 1
    if phase >= nper:
        phase = 0
    return cvi, phase


@numba.njit(cache=True, inline="always")
def ep_transducer(cvi: float, f12: float) -> float:
    """E/P transducer output CVP (-1..1, the air valve opening) for CVI, with fault f12."""
    cvp = interp(clip(cvi, -1.0, 1.0), _EP_X, _EP_Y)
    return clip(clip(cvp * (1.0 - clip(f12, -1.0, 1.0)), -1.0, 1.0), -1.0, 1.0)


# --- pneumatic chamber ----------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def air_flow(
    cvp: float, pz: float, pzmin: float, ps_prev: float, cair: float, area: float,
    f9: float, f10: float,
) -> tuple[float, float]:  # fmt: skip
    """Air mass flow into the chamber (kg/s) and the effective diaphragm area (m^2).

    The chamber opens to the supply ``pz`` (Pa; no air below ``pzmin``) when ``cvp > 0``
    and to the atmosphere otherwise; ``ps_prev`` is the gauge chamber pressure of the
    previous step (Pa). Faults f9 and f10 let air leak out; f10 also shrinks the area.
    """
    psrc = 0.0
    if cvp > 0.0 and pz >= pzmin:
        psrc = pz
    dpa = psrc - ps_prev
    sq = math.sqrt(abs(dpa))
    mdot = cair * abs(cvp) * (sq if dpa >= 0.0 else -sq)
    if dpa == 0.0:
        mdot = 0.0
    f9 = clip(f9, 0.0, 1.0)
    f10 = clip(f10, 0.0, 1.0)
    if f9 > 0.0 or f10 > 0.0:
        mdot -= 0.1 * (f9 + f10) * math.sqrt(abs(ps_prev)) * 2e-6
    return mdot, area * (1.0 - f10)


# --- servomotor force balance and the Runge-Kutta step ---------------------------------------


@numba.njit(cache=True, inline="always")
def velocity_reset(
    vel: float, at_low: bool, at_high: bool, was_at_bound: bool
) -> tuple[float, bool]:
    """Rod velocity (m/s), zeroed when the stem reaches or leaves a travel bound, and the flag."""
    at_bound = at_low or at_high
    if at_bound != was_at_bound:
        vel = 0.0
    return vel, at_bound


@numba.njit(cache=True, inline="always")
def static_force(mass: float, fvc: float, kspr: float, x: float, x0: float, f11: float) -> float:
    """The forces on the rod that do not depend on the chamber pressure or velocity, N.

    Weight, the vena-contracta force ``fvc`` and the spring (stiffness ``kspr`` N/m, preload
    ``x0`` m, at stem position ``x`` m), weakened by fault f11.
    """
    return mass * GRAVITY - fvc - kspr * (x + x0) * (1.0 - clip(f11, 0.0, 1.0))


@numba.njit(cache=True, inline="always")
def _accel(
    pabs: float, v: float, patm: float, aef: float, fconst: float, visc: float,
    mass: float, at_low: bool, at_high: bool,
) -> float:  # fmt: skip
    """Rod acceleration, m/s^2: ``M a = F + Ae (p - patm) - c v``, cut at a bound it presses."""
    f = fconst + aef * (pabs - patm) - visc * v
    if f <= 0.0:
        if at_low:
            return 0.0
    elif at_high:
        return 0.0
    return f / mass


@numba.njit(cache=True, inline="always")
def _derivatives(
    u: float, y1: float, y2: float, p: float, v: float, mi: float, tau: float, npoly: float,
    mdot: float, aef: float, vol: float, patm: float, fconst: float, visc: float,
    mass: float, at_low: bool, at_high: bool,
) -> tuple[float, float, float, float]:  # fmt: skip
    """Time derivatives of the two set-point lags, the chamber pressure and the rod velocity.

    ``mi`` is the inverse air mass (1/kg) at this stage; the polytropic law
    ``dp/dt = n p (dm/dt / m - Ae v / V)`` uses the velocity limited to 0.02 m/s.
    """
    ky1 = (u - y1) / tau
    ky2 = (y1 - y2) / tau
    vs = clip(v, -0.02, 0.02)
    kp = npoly * p * (mdot * mi - aef * vs / vol)
    kv = _accel(p, v, patm, aef, fconst, visc, mass, at_low, at_high)
    return ky1, ky2, kp, kv


@numba.njit(cache=True, inline="always")
def rk4(
    h: float, u: float, y1: float, y2: float, m: float, pabs: float, vel: float, xr: float,
    tau: float, npoly: float, mdot: float, aef: float, vol: float, patm: float,
    fconst: float, visc: float, mass: float, at_low: bool, at_high: bool, stroke: float,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """One classical Runge-Kutta step of length ``h`` (s) of the continuous states.

    The set-point lags ``y1``, ``y2`` (input ``u``), air mass ``m`` (kg, Euler: its rate
    ``mdot`` is held over the step), absolute chamber pressure ``pabs`` (Pa), rod velocity
    ``vel`` (m/s) and rod position ``xr`` (m); the discrete inputs (``mdot``, the effective
    area ``aef``, chamber volume ``vol``, force ``fconst``, bound flags) are held.
    Returns the new ``y1, y2, m, pabs, vel, xr``, with ``m``, ``pabs`` and ``xr`` limited.
    """
    mi = 1.0 / m if m > 0.0 else 0.0
    a1, a2, ap, av = _derivatives(u, y1, y2, pabs, vel, mi, tau, npoly, mdot, aef, vol, patm,
                                  fconst, visc, mass, at_low, at_high)  # fmt: skip
    ma = m + 0.5 * h * mdot
    mi = 1.0 / ma if ma > 0.0 else 0.0
    vb = vel + 0.5 * h * av
    b1, b2, bp, bv = _derivatives(u, y1 + 0.5 * h * a1, y2 + 0.5 * h * a2, pabs + 0.5 * h * ap,
                                  vb, mi, tau, npoly, mdot, aef, vol, patm, fconst, visc, mass,
                                  at_low, at_high)  # fmt: skip
    vc = vel + 0.5 * h * bv
    c1, c2, cp, cv = _derivatives(u, y1 + 0.5 * h * b1, y2 + 0.5 * h * b2, pabs + 0.5 * h * bp,
                                  vc, mi, tau, npoly, mdot, aef, vol, patm, fconst, visc, mass,
                                  at_low, at_high)  # fmt: skip
    md = m + h * mdot
    mi = 1.0 / md if md > 0.0 else 0.0
    vd = vel + h * cv
    d1, d2, dp, dv = _derivatives(u, y1 + h * c1, y2 + h * c2, pabs + h * cp, vd, mi, tau,
                                  npoly, mdot, aef, vol, patm, fconst, visc, mass, at_low,
                                  at_high)  # fmt: skip
    h6 = h / 6.0
    return (
        y1 + h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
        y2 + h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2),
        clip(m + h * mdot, 0.0, 0.1),
        clip(pabs + h6 * (ap + 2.0 * bp + 2.0 * cp + dp), 0.0, 700000.0),
        vel + h6 * (av + 2.0 * bv + 2.0 * cv + dv),
        clip(xr + h6 * (vel + 2.0 * vb + 2.0 * vc + vd), -0.05 * stroke, 1.25 * stroke),
    )
