"""The control valve and its bypass in the DAMADICS kernel: water properties, flow, flow force.

Equal-percentage ``Kvr = exp(-5 X)`` (linear to 0 over the last 2.5 %), water density and
vapour pressure from T1, choked flow by ``dp_allow = Km (P1 - rc pv)``,
``Q = 100 Kv sqrt(dp[MPa] / rho)`` m^3/h, the vena-contracta force ``dp / Km`` times the plug
area; a bypass valve in parallel (f18). Faults f2 (sedimentation), f3 (erosion), f5
(external leakage), f6 (internal leakage) and f18 (bypass) act here.

numba's cache of the functions in other modules that call these does not notice edits
here: after changing this file, delete the package's ``__pycache__`` (see ``_model``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._lookup import clip, interp

__all__ = ["medium", "valve_and_bypass"]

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


@numba.njit(cache=True, inline="always")
def _vapour_pa(t_degc: float) -> float:
    """Vapour pressure of water, Pa, at ``t_degc``."""
    return math.exp(math.log(10.0) * (-2141.0 / (t_degc + 273.15) + 10.7167))


@numba.njit(cache=True)
def _density(p1e: float, t1: float) -> float:
    """Water density, kg/m^3, from temperature (clipped 0..110 degC) and pressure."""
    tc = clip(t1, 0.0, 110.0)
    if tc >= 30.0:
        rho0 = 1000.0 - (((tc - 4.0) ** 2 / 466700.0) * (tc + 273.0) * 1000.0 * (350.0 - tc)) / (
            (tc + 67.0) * (365.0 - tc)
        )
    else:
        rho0 = 1000.0 - (((tc - 4.0) ** 2) / 503570.0) * (tc + 283.0) * 1000.0 / (tc + 67.2)
    return rho0 / (1.0 - interp(tc, _CW_X, _CW_Y) * p1e)


@numba.njit(cache=True)
def medium(p1: float, t1: float) -> tuple[float, float, float, float]:
    """Vapour pressure, effective inlet pressure max(P1, pv), density and rc of the water.

    Parameters
    ----------
    p1 : float
        Inlet pressure, Pa.
    t1 : float
        Medium temperature, degC.

    Returns
    -------
    pv, p1e : float
        Vapour pressure and effective inlet pressure, Pa.
    rho : float
        Density, kg/m^3.
    rc : float
        Critical pressure ratio.
    """
    pv = _vapour_pa(t1)
    p1e = p1 if p1 > pv else pv
    return pv, p1e, _density(p1e, t1), interp(p1e, _RC_X, _RC_Y)


@numba.njit(cache=True)
def _valve(
    xrel: float, p2: float, pv: float, p1e: float, rho: float, rc: float, f2: float,
    f3: float, f6: float, kv: float, kvexp: float, plug: float,
) -> tuple[float, float]:  # fmt: skip
    """Flow through the control valve (t/h) and the vena-contracta force (N)."""
    xf = clip(xrel + 0.2 * clip(f2, 0.0, 1.0), 0.0, 1.0)
    xf = clip(xf - 0.1 * clip(f3, 0.0, 1.0), 0.0, 1.0)
    a = xf if xf < 0.975 else 0.975
    eq = math.exp(-kvexp * a)
    kvr = eq
    if xf > 0.975:
        kvr = eq - (xf - 0.975) * eq / (1.0 - 0.975)
    kvr = clip(kvr * (1.0 - 0.2 * clip(f2, 0.0, 1.0)), 0.0, 1.0)
    kvr = clip(kvr * (1.0 + 0.1 * clip(f3, 0.0, 1.0)), 0.0, 1.0)
    kvr = kvr + 0.1 * clip(f6, 0.0, 1.0)
    km = interp(100.0 * xf, _KM_X, _KM_Y)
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
    fs = clip(f18, 0.0, 1.0)
    if fs <= 0.0 or kvb <= 0.0:
        return 0.0
    xb = 1.0 - fs
    km = interp(100.0 * xb, _KMB_X, _KMB_Y)
    pv = _vapour_pa(t1)
    rc = interp(p1, _RC_X, _RC_Y)
    dpa = km * (p1 - rc * pv)
    if dpa < 0.0:
        dpa = 0.0
    dp = p1 - p2
    dpe = dp if dpa > dp else dpa
    return fs * kvb * 100.0 * math.sqrt(abs(dpe * 1e-6 / 1000.0))


@numba.njit(cache=True, inline="always")
def valve_and_bypass(
    xrel: float, p1: float, p2: float, t1: float, water: tuple[float, float, float, float],
    f2: float, f3: float, f5: float, f6: float, f18: float, kv: float, kvexp: float,
    plug: float, kvb: float,
) -> tuple[float, float]:  # fmt: skip
    """Total flow (t/h) and the vena-contracta force on the plug (N).

    Parameters
    ----------
    xrel : float
        Stem position, fraction of the stroke.
    p1, p2 : float
        Inlet and outlet pressures after fault f17, Pa.
    t1 : float
        Medium temperature after fault f7, degC.
    water : tuple of float
        ``medium(p1, t1)``.
    f2, f3, f5, f6, f18 : float
        The fault elements now.
    kv, kvexp, plug, kvb : float
        Flow coefficient, equal-percentage exponent, plug diameter (m), bypass coefficient.
    """
    pv, p1e, rho, rc = water
    fvalve, fvc = _valve(xrel, p2, pv, p1e, rho, rc, f2, f3, f6, kv, kvexp, plug)
    flow = fvalve * (1.0 - 0.05 * clip(f5, 0.0, 1.0))
    if f18 > 0.0:
        flow += _bypass(f18, p1, p2, t1, kvb)
    return flow, fvc
