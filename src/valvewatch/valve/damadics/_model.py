"""The DAMADICS actuator as a fixed-step numba kernel (DABLib v1.22 ``CoreAct+`` block).

Structure and constants follow the Simulink library block by block:

* **Positioner.** CV passes two first-order lags (0.3 s each, input limited to 0..1.024);
  a digital P controller (gain 100, updated every 35 ms, output held) compares the filtered
  set point with the position feedback PV and drives the E/P transducer through its
  non-linear characteristic (dead zone around 0, asymmetric: the venting side saturates at
  -0.55). The feedback PV comes from a potentiometer on a lever of length ``stroke``:
  ``PV = 0.5 + asin((X - stroke/2) / stroke) / 60 deg``, after an optional backlash (f15).
* **Pneumatic chamber.** The E/P output ``CVP`` in -1..1 opens the chamber to the supply
  (``CVP > 0``; no air when the supply is below 120 kPa) or to the atmosphere (``CVP <= 0``):
  ``dm/dt = c_air |CVP| sgn(dp) sqrt(|dp|) - m_leak``, and the chamber pressure follows the
  polytropic law ``dp/dt = n p (dm/dt / m - Ae v / V)``, ``V = V0 + Ae x_r``, with ``v`` and
  ``x_r`` the velocity and position of the rod's force balance (before the friction dead band).
  One deliberate departure from DABLib's wiring: its ``CVP/Ps converter`` takes ``V`` from
  the stem position X (after the dead band) but ``dV/dt`` from the rod velocity, which
  disagrees with its own law (the model description's continuity and polytropic equations,
  ``p V = m R T`` for ``n = 1``) whenever the rod crosses the dead band with X held. Each
  reversal at a different X then shifts ``p V / m`` a little, the air mass drifts away from
  ``p V / (R T)`` (by 10 % in 30 000 s of DGen's signals) and with it the pneumatic loop's
  gain and the mean stem position. ``V`` from the rod keeps the law consistent; it moves
  ``V`` by at most ``Ae`` times half the dead band (0.1 % of the chamber).
* **Servomotor.** ``M a = M g + Ae Ps - Fvc - k (X + x0) - c v``; the rod position passes a
  backlash (the friction dead band, 1 % of the stroke) and the travel bounds 0..Hb; the force
  is cut at a bound it pushes against and the velocity is reset when a bound is reached or
  left.
* **Valve.** Equal-percentage ``Kvr = exp(-5 X)`` (linear to 0 over the last 2.5 %), water
  density and vapour pressure from T1, choked flow by ``dp_allow = Km (P1 - rc pv)``,
  ``Q = 100 Kv sqrt(dp[MPa] / rho)`` m^3/h, the vena-contracta force ``dp / Km`` times the
  plug area; a bypass valve in parallel (f18).

The continuous states (two lags, air mass, chamber pressure, rod velocity and position) are
integrated with the classical Runge-Kutta method at the internal step, the discrete parts
(backlash memories, direction decoders, the held controller output and Simulink's one-step
``Memory`` blocks) are updated once per step, as Simulink's ode4 does.

This module holds the vector layouts and the time loop (:func:`run`); the blocks are in
``_actuator`` (faults, positioner, chamber, servomotor, Runge-Kutta step), ``_valve_flow``
(water properties, valve and bypass) and ``_lookup`` (saturation and look-up tables).

numba's on-disk cache (``cache=True``) is checked against the source file of the cached
function only: a change to ``_actuator.py``, ``_valve_flow.py``, ``_lookup.py`` or the
constants of ``_params.py`` leaves the cached :func:`run` (and the cached callers of the
changed functions) stale. After editing those, delete this package's ``__pycache__``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from ._actuator import (
    active_faults,
    air_flow,
    controller,
    cv_input,
    ep_transducer,
    external_faults,
    fault,
    lerp,
    position_feedback,
    rk4,
    static_force,
    stem_position,
    velocity_reset,
)
from ._params import ActuatorParams
from ._valve_flow import medium, valve_and_bypass

__all__ = ["N_OUT", "N_STATE", "advance_compiled", "initial_state", "pack_params", "run"]

# Parameter vector layout.
(P_STROKE, P_AREA, P_K, P_X0, P_MASS, P_VISC, P_HYST, P_V0, P_T0, P_NPOLY, P_CAIR, P_PZ,
 P_PZMIN, P_PATM, P_TAU, P_KP, P_PERIOD, P_KV, P_KVEXP, P_PLUG, P_KVB) = range(21)  # fmt: skip
N_PARAM = 21

# State vector layout.
(S_Y1, S_Y2, S_M, S_PABS, S_V, S_XR, S_XPREV, S_PSPREV, S_H1, S_D1, S_XI1, S_H2, S_D2,
 S_XI2, S_CVI, S_PHASE, S_RESET) = range(17)  # fmt: skip
N_STATE = 17

# Output layout: physical X (fraction), F (t/h), Ps (Pa), CVI (-1..1), Pz (Pa), P1, P2 (Pa),
# T1 (degC) entering the model, and X' (the position sensor, fraction, before noise).
(O_X, O_F, O_PS, O_CVI, O_PZ, O_P1, O_P2, O_T1, O_XM) = range(9)  # fmt: skip
N_OUT = 9


def pack_params(p: ActuatorParams) -> NDArray[np.float64]:
    """The parameter vector of the kernel for one actuator."""
    v = np.empty(N_PARAM)
    v[P_STROKE] = p.stroke_m
    v[P_AREA] = p.diaphragm_area_m2
    v[P_K] = p.spring_n_per_m
    v[P_X0] = p.spring_preload_m
    v[P_MASS] = p.moving_mass_kg
    v[P_VISC] = p.viscous_n_s_per_m
    v[P_HYST] = p.hysteresis
    v[P_V0] = p.dead_volume_m3
    v[P_T0] = p.air_temperature_k
    v[P_NPOLY] = p.polytropic_index
    v[P_CAIR] = p.air_flow_coefficient
    v[P_PZ] = p.supply_pa
    v[P_PZMIN] = p.min_supply_pa
    v[P_PATM] = p.atmospheric_pa
    v[P_TAU] = p.setpoint_filter_s
    v[P_KP] = p.positioner_gain
    v[P_PERIOD] = p.positioner_period_s
    v[P_KV] = p.kv
    v[P_KVEXP] = p.kv_exponent
    v[P_PLUG] = p.plug_diameter_m
    v[P_KVB] = p.bypass_kv
    return v


def initial_state(p: ActuatorParams) -> NDArray[np.float64]:
    """DABLib's initial state: valve open (X = 0), chamber vented, everything at rest."""
    s = np.zeros(N_STATE)
    s[S_M] = p.initial_air_mass_kg
    s[S_PABS] = p.atmospheric_pa
    return s


@numba.njit(cache=True, inline="always")
def _record(
    o: NDArray[np.float64], k: int, xrel: float, flow: float, ps: float, cvi: float,
    pz: float, p1: float, p2: float, t1: float, xmeas: float,
) -> None:  # fmt: skip
    """Write the outputs of output sample ``k`` into ``o`` of shape (N_OUT, n)."""
    o[O_X, k] = xrel
    o[O_F, k] = flow
    o[O_PS, k] = ps
    o[O_CVI, k] = cvi
    o[O_PZ, k] = pz
    o[O_P1, k] = p1
    o[O_P2, k] = p2
    o[O_T1, k] = t1
    o[O_XM, k] = xmeas


@numba.njit(cache=True)
def _simulate_valve(
    pr: NDArray[np.float64], cv: NDArray[np.float64], p1: NDArray[np.float64],
    p2: NDArray[np.float64], t1: NDArray[np.float64], linear: bool,
    cv_noise: NDArray[np.float64], fval: NDArray[np.float64], fstart: NDArray[np.float64],
    framp: NDArray[np.float64], fstop: NDArray[np.float64], t0: float, dt: float, sub: int,
    st: NDArray[np.float64], out: NDArray[np.float64],
) -> None:  # fmt: skip
    """Advance one actuator: the rows of :func:`run`'s arguments for one valve.

    The state is carried in scalars over the internal steps and written back to ``st`` at
    the end; the outputs are recorded at the first internal step of each output sample.
    """
    h = dt / sub
    noisy = cv_noise.size > 0
    nper = max(1, round(pr[P_PERIOD] / h))  # controller period, internal steps
    stroke, area, kspr, x0, mass = pr[P_STROKE], pr[P_AREA], pr[P_K], pr[P_X0], pr[P_MASS]
    visc, hyst, v0, npoly, cair = pr[P_VISC], pr[P_HYST], pr[P_V0], pr[P_NPOLY], pr[P_CAIR]
    pz0, pzmin, patm, tau, kp = pr[P_PZ], pr[P_PZMIN], pr[P_PATM], pr[P_TAU], pr[P_KP]
    kv, kvexp, plug, kvb = pr[P_KV], pr[P_KVEXP], pr[P_PLUG], pr[P_KVB]
    active, nact = active_faults(fval)
    y1, y2, m, pabs, vel, xr = st[S_Y1], st[S_Y2], st[S_M], st[S_PABS], st[S_V], st[S_XR]
    xprev, psprev, cvi, phase = st[S_XPREV], st[S_PSPREV], st[S_CVI], int(st[S_PHASE])
    h1, d1, xi1, h2, d2, xi2 = st[S_H1], st[S_D1], st[S_XI1], st[S_H2], st[S_D2], st[S_XI2]
    reset_prev = st[S_RESET] > 0.5
    f = np.zeros(fval.shape[0])
    c_p1 = c_t1 = math.nan
    water = (0.0, 0.0, 0.0, 0.0)
    for k in range(out.shape[1]):
        for js in range(sub):
            t = t0 + (k * sub + js) * h
            if linear:
                w = js / sub
                cvk, p1k = lerp(cv[k], cv[k + 1], w), lerp(p1[k], p1[k + 1], w)
                p2k, t1k = lerp(p2[k], p2[k + 1], w), lerp(t1[k], t1[k + 1], w)
            else:
                cvk, p1k, p2k, t1k = cv[k], p1[k], p2[k], t1[k]
            for a in range(nact):
                j = active[a]
                f[j] = fault(t, fval, fstart, framp, fstop, j)
            t1f, p1f, p2f, pzf = external_faults(t1k, p1k, p2k, pz0, f[6], f[15], f[16])
            cvin = cv_input(cvk, noisy, cv_noise[k * sub + js] if noisy else 0.0, t)
            # servomotor: friction dead band and travel bounds
            x, at_low, at_high, d1, h1 = stem_position(
                xr, xprev, stroke, hyst, f[0], f[1], f[2], f[3], f[7], xi1, d1, h1
            )
            xi1 = xr
            # valve: flow and flow force; water properties only change with P1, T1
            xrel = x / stroke
            if p1f != c_p1 or t1f != c_t1:
                c_p1, c_t1 = p1f, t1f
                water = medium(p1f, t1f)
            flow, fvc = valve_and_bypass(
                xrel, p1f, p2f, t1f, water, f[1], f[2], f[4], f[5], f[17], kv, kvexp, plug, kvb
            )
            # positioner: feedback, P controller held between updates, E/P transducer
            xmeas, pv, xi2, d2, h2 = position_feedback(x, stroke, f[12], f[14], xi2, d2, h2)
            cvi, phase = controller(phase, nper, cvi, kp, y2, pv)
            cvp = ep_transducer(cvi, f[11])
            # chamber: air flow (leaks f9, f10)
            mdot, aef = air_flow(cvp, pzf, pzmin, psprev, cair, area, f[8], f[9])
            ps = pabs - patm
            if js == 0:
                _record(out, k, xrel, flow, ps, cvi, pzf, p1f, p2f, t1f, xmeas)
            # servomotor: velocity reset at a travel bound, force balance
            vel, reset_prev = velocity_reset(vel, at_low, at_high, reset_prev)
            fconst = static_force(mass, fvc, kspr, xprev, x0, f[10])
            # chamber volume from the rod, whose velocity the pressure law uses (module doc)
            y1, y2, m, pabs, vel, xr = rk4(h, cvin, y1, y2, m, pabs, vel, xr, tau, npoly, mdot,
                                           aef, v0 + aef * xr, patm, fconst, visc, mass,
                                           at_low, at_high, stroke)  # fmt: skip
            xprev, psprev = x, ps  # one-step memories
    st[S_Y1], st[S_Y2], st[S_M], st[S_PABS], st[S_V], st[S_XR] = y1, y2, m, pabs, vel, xr
    st[S_XPREV], st[S_PSPREV], st[S_CVI], st[S_PHASE] = xprev, psprev, cvi, phase
    st[S_H1], st[S_D1], st[S_XI1], st[S_H2], st[S_D2], st[S_XI2] = h1, d1, xi1, h2, d2, xi2
    st[S_RESET] = 1.0 if reset_prev else 0.0


#: The kernel that advances one actuator, for compiled code (``valvewatch.closedloop``).
advance_compiled = _simulate_valve


@numba.njit(cache=True)
def run(
    prm: NDArray[np.float64],
    cv: NDArray[np.float64],
    p1: NDArray[np.float64],
    p2: NDArray[np.float64],
    t1: NDArray[np.float64],
    linear: bool,
    cv_noise: NDArray[np.float64],
    fval: NDArray[np.float64],
    fstart: NDArray[np.float64],
    framp: NDArray[np.float64],
    fstop: NDArray[np.float64],
    t0: float,
    dt: float,
    sub: int,
    state: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """Advance a batch of actuators over ``n`` output samples of ``sub`` internal steps each.

    ``prm``: (nv, N_PARAM) parameter vectors (:func:`pack_params`); ``cv``, ``p1``, ``p2``,
    ``t1``: (nv, n + 1) inputs at the output instants (the last column is only read for
    linear interpolation); ``cv_noise``: (nv, n * sub) noise added to CV at each internal
    step (or shape (nv, 0) for none); ``fval``, ``fstart``, ``framp``, ``fstop``: (nv, n_faults)
    fault element values and timing; ``t0``, ``dt``: time of the first output sample and the
    output sample time, s; ``state``: (nv, N_STATE), updated; ``out``: (nv, N_OUT, n), the
    outputs at the output instants ``t0 + k dt``.
    """
    for i in range(cv.shape[0]):
        _simulate_valve(prm[i], cv[i], p1[i], p2[i], t1[i], linear, cv_noise[i], fval[i],
                        fstart[i], framp[i], fstop[i], t0, dt, sub, state[i], out[i])  # fmt: skip
