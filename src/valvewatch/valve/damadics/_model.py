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
  polytropic law ``dp/dt = n p (dm/dt / m - Ae v / V)``, ``V = V0 + Ae X``.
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
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from ._params import GRAVITY, ActuatorParams

__all__ = ["N_OUT", "N_STATE", "initial_state", "pack_params", "run"]

# E/P transducer characteristic (CVI -> CVP).
_EP_X = np.array([-1.00, -0.94, -0.54, 0.46, 0.86, 1.00])
_EP_Y = np.array([-0.55, -0.55, -0.02, 0.02, 1.00, 1.00])
# Valve recovery coefficient Km over X % (main valve, bypass valve).
_KM_X = np.array([0.0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 99, 100])
_KM_Y = np.array([1.00, 0.95, 0.90, 0.85, 0.785, 0.725, 0.67, 0.61, 0.555, 0.5, 0.45, 0.40])
_KMB_X = np.array([0.0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100])
_KMB_Y = np.array([0.45, 0.5, 0.555, 0.61, 0.67, 0.725, 0.785, 0.85, 0.90, 0.95, 1.00])
# Critical pressure ratio of water over the inlet pressure, Pa.
_RC_X = np.array([0.0, 1723763, 3447527, 6895055, 13790111, 17237639, 20685166])
_RC_Y = np.array([0.94, 0.87, 0.84, 0.79, 0.75, 0.725, 0.685])
# Compressibility of water over temperature, 1/Pa.
_CW_X = np.array([0.0, 10, 20, 50, 110])
_CW_Y = np.array([5.26e-10, 5.02e-10, 4.81e-10, 4.69e-10, 4.42e-10])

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
def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


@numba.njit(cache=True)
def _interp(x: float, xs: NDArray[np.float64], ys: NDArray[np.float64]) -> float:
    """Simulink's 1-D look-up: linear interpolation, linear extrapolation at the ends."""
    n = xs.size
    i = 0
    if x >= xs[n - 1]:
        i = n - 2
    elif x > xs[0]:
        while x > xs[i + 1]:
            i += 1
    return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])


@numba.njit(cache=True, inline="always")
def _vapour_pa(t_degc: float) -> float:
    return math.exp(math.log(10.0) * (-2141.0 / (t_degc + 273.15) + 10.7167))


@numba.njit(cache=True)
def _density(p1e: float, t1: float) -> float:
    """Water density, kg/m^3, from temperature (clipped 0..110 degC) and pressure."""
    tc = _clip(t1, 0.0, 110.0)
    if tc >= 30.0:
        rho0 = 1000.0 - (((tc - 4.0) ** 2 / 466700.0) * (tc + 273.0) * 1000.0 * (350.0 - tc)) / (
            (tc + 67.0) * (365.0 - tc)
        )
    else:
        rho0 = 1000.0 - (((tc - 4.0) ** 2) / 503570.0) * (tc + 283.0) * 1000.0 / (tc + 67.2)
    return rho0 / (1.0 - _interp(tc, _CW_X, _CW_Y) * p1e)


@numba.njit(cache=True)
def _medium(p1: float, t1: float) -> tuple[float, float, float, float]:
    """Vapour pressure, effective inlet pressure max(P1, pv), density and rc of the water."""
    pv = _vapour_pa(t1)
    p1e = p1 if p1 > pv else pv
    return pv, p1e, _density(p1e, t1), _interp(p1e, _RC_X, _RC_Y)


@numba.njit(cache=True)
def _valve(
    xrel: float, p2: float, pv: float, p1e: float, rho: float, rc: float, f2: float,
    f3: float, f6: float, kv: float, kvexp: float, plug: float,
) -> tuple[float, float]:  # fmt: skip
    """Flow through the control valve (t/h) and the vena-contracta force (N)."""
    xf = _clip(xrel + 0.2 * _clip(f2, 0.0, 1.0), 0.0, 1.0)
    xf = _clip(xf - 0.1 * _clip(f3, 0.0, 1.0), 0.0, 1.0)
    a = xf if xf < 0.975 else 0.975
    eq = math.exp(-kvexp * a)
    kvr = eq
    if xf > 0.975:
        kvr = eq - (xf - 0.975) * eq / (1.0 - 0.975)
    kvr = _clip(kvr * (1.0 - 0.2 * _clip(f2, 0.0, 1.0)), 0.0, 1.0)
    kvr = _clip(kvr * (1.0 + 0.1 * _clip(f3, 0.0, 1.0)), 0.0, 1.0)
    kvr = kvr + 0.1 * _clip(f6, 0.0, 1.0)
    km = _interp(100.0 * xf, _KM_X, _KM_Y)
    dpa = km * (p1e - rc * pv)
    if dpa < 0.0:
        dpa = 0.0
    dp = p1e - p2
    dpe = dp if dpa > dp else dpa
    q = kvr * kv * 100.0 * math.sqrt(abs(dpe * 1e-6 / rho))
    fvc = dp / km * math.pi * plug * plug / 4.0
    return q * rho / 1000.0, fvc


@numba.njit(cache=True)
def _bypass(f18: float, p1: float, p2: float, t1: float, kvb: float) -> float:
    """Flow through the bypass valve, m^3/h (DABLib adds it to the t/h of the main valve)."""
    fs = _clip(f18, 0.0, 1.0)
    if fs <= 0.0 or kvb <= 0.0:
        return 0.0
    xb = 1.0 - fs
    km = _interp(100.0 * xb, _KMB_X, _KMB_Y)
    pv = _vapour_pa(t1)
    rc = _interp(p1, _RC_X, _RC_Y)
    dpa = km * (p1 - rc * pv)
    if dpa < 0.0:
        dpa = 0.0
    dp = p1 - p2
    dpe = dp if dpa > dp else dpa
    return fs * kvb * 100.0 * math.sqrt(abs(dpe * 1e-6 / 1000.0))


@numba.njit(cache=True, inline="always")
def _fault(
    t: float, val: NDArray[np.float64], start: NDArray[np.float64],
    ramp: NDArray[np.float64], stop: NDArray[np.float64], j: int,
) -> float:  # fmt: skip
    v = val[j]
    if v == 0.0 or t < start[j] or t >= stop[j]:
        return 0.0
    r = ramp[j]
    if r <= 0.0:
        return v
    fr = (t - start[j]) / r
    return v if fr >= 1.0 else v * fr


@numba.njit(cache=True, inline="always")
def _accel(
    pabs: float, v: float, patm: float, aef: float, fconst: float, visc: float,
    mass: float, at_low: bool, at_high: bool,
) -> float:  # fmt: skip
    f = fconst + aef * (pabs - patm) - visc * v
    if f <= 0.0:
        if at_low:
            return 0.0
    elif at_high:
        return 0.0
    return f / mass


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

    ``cv``, ``p1``, ``p2``, ``t1``: (nv, n + 1) inputs at the output instants (the last column
    is only read for linear interpolation); ``cv_noise``: (nv, n * sub) noise added to CV at
    each internal step (or shape (nv, 0) for none); ``fval``, ``fstart``, ``framp``,
    ``fstop``: (nv, 19) fault element values and timing; ``state``: (nv, N_STATE), updated;
    ``out``: (nv, N_OUT, n), the outputs at the output instants ``t0 + k dt``.
    """
    nv = cv.shape[0]
    n = out.shape[2]
    h = dt / sub
    noisy = cv_noise.shape[1] > 0
    for i in range(nv):
        pr = prm[i]
        stroke = pr[P_STROKE]
        area = pr[P_AREA]
        kspr = pr[P_K]
        x0 = pr[P_X0]
        mass = pr[P_MASS]
        visc = pr[P_VISC]
        hyst = pr[P_HYST]
        v0 = pr[P_V0]
        npoly = pr[P_NPOLY]
        cair = pr[P_CAIR]
        pz0 = pr[P_PZ]
        pzmin = pr[P_PZMIN]
        patm = pr[P_PATM]
        tau = pr[P_TAU]
        kp = pr[P_KP]
        kv = pr[P_KV]
        kvexp = pr[P_KVEXP]
        plug = pr[P_PLUG]
        kvb = pr[P_KVB]
        nper = round(pr[P_PERIOD] / h)
        if nper < 1:
            nper = 1
        fv = fval[i]
        fs_ = fstart[i]
        fr_ = framp[i]
        fe_ = fstop[i]
        active = np.empty(19, np.int64)
        nact = 0
        for j in range(19):
            if fv[j] != 0.0:
                active[nact] = j
                nact += 1
        st = state[i]
        y1 = st[S_Y1]
        y2 = st[S_Y2]
        m = st[S_M]
        pabs = st[S_PABS]
        vel = st[S_V]
        xr = st[S_XR]
        xprev = st[S_XPREV]
        psprev = st[S_PSPREV]
        h1 = st[S_H1]
        d1 = st[S_D1]
        xi1 = st[S_XI1]
        h2 = st[S_H2]
        d2 = st[S_D2]
        xi2 = st[S_XI2]
        cvi = st[S_CVI]
        phase = int(st[S_PHASE])
        reset_prev = st[S_RESET] > 0.5
        f = np.zeros(19)
        c_p1 = math.nan
        c_t1 = math.nan
        c_pv = c_p1e = c_rho = c_rc = 0.0
        for k in range(n):
            for js in range(sub):
                t = t0 + (k * sub + js) * h
                if linear:
                    w = js / sub
                    cvk = cv[i, k] + w * (cv[i, k + 1] - cv[i, k])
                    p1k = p1[i, k] + w * (p1[i, k + 1] - p1[i, k])
                    p2k = p2[i, k] + w * (p2[i, k + 1] - p2[i, k])
                    t1k = t1[i, k] + w * (t1[i, k + 1] - t1[i, k])
                else:
                    cvk = cv[i, k]
                    p1k = p1[i, k]
                    p2k = p2[i, k]
                    t1k = t1[i, k]
                for a in range(nact):
                    j = active[a]
                    f[j] = _fault(t, fv, fs_, fr_, fe_, j)
                # --- external faults: f7 (temperature), f16 (supply), f17 (pressures)
                t1f = _clip(t1k, 0.0, 200.0)
                if f[6] > 0.0:
                    t1f = _clip(t1f + 200.0 + 100.0 * _clip(f[6], 0.0, 1.0), 0.0, 300.0)
                f17 = _clip(f[16], -1.0, 1.0)
                if f17 > 0.0:
                    p1f = _clip(p1k, 0.0, 4e6)
                    p2f = _clip(p2k * (1.0 - f17), 0.0, 4e6)
                else:
                    p1f = _clip(p1k * (1.0 + f17), 0.0, 4e6)
                    p2f = _clip(p2k, 0.0, 4e6)
                pzf = pz0 * (1.0 - _clip(f[15], 0.0, 1.0))
                # --- CV enters through its transducer (0..1, with noise)
                cvin = _clip(cvk, 0.0, 1.0)
                if noisy:
                    cvin = _clip(
                        cvin + cv_noise[i, k * sub + js] + 0.0025 * math.sin(2 * math.pi * 50 * t),
                        0.0,
                        1.0,
                    )
                # --- servomotor: travel bound, friction dead band, position
                hb = stroke * (1.0 - 0.2 * _clip(f[1], -1.0, 1.0))
                hb = _clip(hb, 0.0, stroke) * (1.0 - _clip(f[0], 0.0, 1.0))
                hb = _clip(hb, 0.0, stroke) * (1.0 + 0.1 * _clip(f[2], -1.0, 1.0))
                if hb < 0.0:
                    hb = 0.0
                db = _clip(stroke * (hyst + _clip(f[3], -1.0, 1.0)), 0.0, stroke)
                f8 = _clip(f[7], 0.0, 1.0)
                if f8 > 0.0:
                    db = _clip(db * (1.0 + 0.5 * f8 * (1.0 - xprev / stroke)), 0.0, stroke)
                dx = xr - xi1
                if dx > 0.0:
                    d1 = 1.0
                elif dx < 0.0:
                    d1 = 0.0
                xi1 = xr
                if d1 > 0.5:
                    bo = xr - 0.5 * db
                    if h1 > bo:
                        bo = h1
                else:
                    bo = xr + 0.5 * db
                    if h1 < bo:
                        bo = h1
                h1 = bo
                xpos = bo if bo > 0.0 else 0.0
                at_high = hb <= xpos
                x = hb if at_high else xpos
                at_low = xprev <= 0.0
                # --- valve flow and flow force
                xrel = x / stroke
                if p1f != c_p1 or t1f != c_t1:  # water properties only change with P1, T1
                    c_p1, c_t1 = p1f, t1f
                    c_pv, c_p1e, c_rho, c_rc = _medium(p1f, t1f)
                fvalve, fvc = _valve(
                    xrel, p2f, c_pv, c_p1e, c_rho, c_rc, f[1], f[2], f[5], kv, kvexp, plug
                )
                flow = fvalve * (1.0 - 0.05 * _clip(f[4], 0.0, 1.0))
                if f[17] > 0.0:
                    flow += _bypass(f[17], p1f, p2f, t1f, kvb)
                # --- position sensor (f13) and positioner feedback (f15)
                xs = _clip(x, -0.25 * stroke, 1.25 * stroke) * (
                    1.0 + 1.25 * _clip(f[12], -1.0, 1.0)
                )
                xfb = _clip(xs, -0.25 * stroke, 1.25 * stroke)
                xmeas = _clip(xs, 0.0, stroke) / stroke
                sig = _clip(xfb, -0.01, 0.05)
                dbp = stroke * _clip(f[14], 0.0, 1.0)
                dx = sig - xi2
                if dx > 0.0:
                    d2 = 1.0
                elif dx < 0.0:
                    d2 = 0.0
                xi2 = sig
                if d2 > 0.5:
                    bo = sig - 0.5 * dbp
                    if h2 > bo:
                        bo = h2
                else:
                    bo = sig + 0.5 * dbp
                    if h2 < bo:
                        bo = h2
                h2 = bo
                pv = 0.5 + math.asin((bo - 0.5 * stroke) / stroke) * (180.0 / math.pi) / 60.0
                pv = _clip(pv, -2.0, 2.0)
                # --- digital P controller, held between updates
                if phase == 0:
                    cvi = _clip(_clip(kp * (_clip(y2, -128.0, 127.0) - pv), -128.0, 127.0),
                                -1.0, 1.0)  # fmt: skip
                phase += 1
                if phase >= nper:
                    phase = 0
                # --- E/P transducer (f12)
                cvp = _interp(_clip(cvi, -1.0, 1.0), _EP_X, _EP_Y)
                cvp = _clip(_clip(cvp * (1.0 - _clip(f[11], -1.0, 1.0)), -1.0, 1.0), -1.0, 1.0)
                # --- air flow into the chamber, leakage (f9, f10)
                psrc = 0.0
                if cvp > 0.0 and pzf >= pzmin:
                    psrc = pzf
                dpa_ = psrc - psprev
                sq = math.sqrt(abs(dpa_))
                mdot = cair * abs(cvp) * (sq if dpa_ >= 0.0 else -sq)
                if dpa_ == 0.0:
                    mdot = 0.0
                f9 = _clip(f[8], 0.0, 1.0)
                f10 = _clip(f[9], 0.0, 1.0)
                if f9 > 0.0 or f10 > 0.0:
                    mdot -= 0.1 * (f9 + f10) * math.sqrt(abs(psprev)) * 2e-6
                aef = area * (1.0 - f10)
                ps = pabs - patm
                # --- outputs at the output instants
                if js == 0:
                    o = out[i]
                    o[O_X, k] = xrel
                    o[O_F, k] = flow
                    o[O_PS, k] = ps
                    o[O_CVI, k] = cvi
                    o[O_PZ, k] = pzf
                    o[O_P1, k] = p1f
                    o[O_P2, k] = p2f
                    o[O_T1, k] = t1f
                    o[O_XM, k] = xmeas
                # --- velocity reset when a travel bound is reached or left
                rs = at_low or at_high
                if rs != reset_prev:
                    vel = 0.0
                reset_prev = rs
                # --- Runge-Kutta step of the continuous states
                u = cvin if cvin < 1.024 else 1.024
                fconst = mass * GRAVITY - fvc - kspr * (xprev + x0) * (1.0 - _clip(f[10], 0.0, 1.0))
                vol = v0 + aef * x
                mi = 1.0 / m if m > 0.0 else 0.0
                # stage 1
                ky1a = (u - y1) / tau
                ky2a = (y1 - y2) / tau
                vs = _clip(vel, -0.02, 0.02)
                kpa = npoly * pabs * (mdot * mi - aef * vs / vol)
                kva = _accel(pabs, vel, patm, aef, fconst, visc, mass, at_low, at_high)
                kxa = vel
                ma = m + 0.5 * h * mdot
                mi = 1.0 / ma if ma > 0.0 else 0.0
                # stage 2
                y1b = y1 + 0.5 * h * ky1a
                y2b = y2 + 0.5 * h * ky2a
                pb = pabs + 0.5 * h * kpa
                vb = vel + 0.5 * h * kva
                ky1b = (u - y1b) / tau
                ky2b = (y1b - y2b) / tau
                vs = _clip(vb, -0.02, 0.02)
                kpb = npoly * pb * (mdot * mi - aef * vs / vol)
                kvb_ = _accel(pb, vb, patm, aef, fconst, visc, mass, at_low, at_high)
                kxb = vb
                # stage 3
                y1c = y1 + 0.5 * h * ky1b
                y2c = y2 + 0.5 * h * ky2b
                pc = pabs + 0.5 * h * kpb
                vc = vel + 0.5 * h * kvb_
                ky1c = (u - y1c) / tau
                ky2c = (y1c - y2c) / tau
                vs = _clip(vc, -0.02, 0.02)
                kpc = npoly * pc * (mdot * mi - aef * vs / vol)
                kvc = _accel(pc, vc, patm, aef, fconst, visc, mass, at_low, at_high)
                kxc = vc
                # stage 4
                md = m + h * mdot
                mi = 1.0 / md if md > 0.0 else 0.0
                y1d = y1 + h * ky1c
                y2d = y2 + h * ky2c
                pd = pabs + h * kpc
                vd = vel + h * kvc
                ky1d = (u - y1d) / tau
                ky2d = (y1d - y2d) / tau
                vs = _clip(vd, -0.02, 0.02)
                kpd = npoly * pd * (mdot * mi - aef * vs / vol)
                kvd = _accel(pd, vd, patm, aef, fconst, visc, mass, at_low, at_high)
                kxd = vd
                h6 = h / 6.0
                y1 += h6 * (ky1a + 2.0 * ky1b + 2.0 * ky1c + ky1d)
                y2 += h6 * (ky2a + 2.0 * ky2b + 2.0 * ky2c + ky2d)
                pabs = _clip(pabs + h6 * (kpa + 2.0 * kpb + 2.0 * kpc + kpd), 0.0, 700000.0)
                vel += h6 * (kva + 2.0 * kvb_ + 2.0 * kvc + kvd)
                xr = _clip(
                    xr + h6 * (kxa + 2.0 * kxb + 2.0 * kxc + kxd), -0.05 * stroke, 1.25 * stroke
                )
                m = _clip(m + h * mdot, 0.0, 0.1)
                # --- one-step memories
                xprev = x
                psprev = ps
        st[S_Y1] = y1
        st[S_Y2] = y2
        st[S_M] = m
        st[S_PABS] = pabs
        st[S_V] = vel
        st[S_XR] = xr
        st[S_XPREV] = xprev
        st[S_PSPREV] = psprev
        st[S_H1] = h1
        st[S_D1] = d1
        st[S_XI1] = xi1
        st[S_H2] = h2
        st[S_D2] = d2
        st[S_XI2] = xi2
        st[S_CVI] = cvi
        st[S_PHASE] = phase
        st[S_RESET] = 1.0 if reset_prev else 0.0
