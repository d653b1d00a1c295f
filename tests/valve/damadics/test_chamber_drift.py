"""The chamber's air mass keeps to the gas law, so a healthy actuator does not drift.

DABLib takes the chamber volume from the stem position (behind the friction dead band) but
its rate from the rod velocity; with DGen's periodic inputs that made the air mass creep away
from ``p V / (R T)`` and the stem's mean position rise by 0.003 of the stroke in 30 000 s
(``_model``'s docstring). These tests run the noise-free actuator on DGen's sines.
"""

from __future__ import annotations

import numpy as np

from valvewatch.valve.damadics import A3, DAMADICS_FAULTS, simulate_actuator
from valvewatch.valve.damadics import _model as mdl
from valvewatch.valve.damadics._params import R_AIR

HOUR = 3600


def dgen_sines(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """DGen's CV, P1 (Pa) and P2 (Pa) at times ``t`` (s)."""
    cv = 0.5 + 0.25 * np.sin(2 * np.pi * 0.01 * t)
    p1 = 3.5e6 + 175e3 * np.sin(2 * np.pi * 0.1 * t)
    p2 = 2.6e6 + 26e3 * np.sin(2 * t)
    return cv, p1, p2


def test_healthy_mean_position_and_pressure_do_not_drift_over_30000_s():
    dt = 0.25
    t = np.arange(round(30_000 / dt)) * dt
    cv, p1, p2 = dgen_sines(t)
    r = simulate_actuator(cv, p1, p2, 43.0, noise=False, dt=dt, interpolation="linear")
    first, last = slice(0, round(HOUR / dt)), slice(-round(HOUR / dt), None)
    # the hours hold 36 whole CV periods; before the fix the means differed by 0.0029 of the
    # stroke and 430 Pa (DABLib's noise on X' is 0.0014)
    assert abs(r.x[last].mean() - r.x[first].mean()) < 2e-4
    assert abs(r.ps_pa[last].mean() - r.ps_pa[first].mean()) < 30.0
    assert abs(r.flow_t_per_h[last].mean() - r.flow_t_per_h[first].mean()) < 0.03


def test_air_mass_follows_the_isothermal_gas_law():
    # n = 1: the air mass the kernel integrates must stay p V / (R T), V = V0 + Ae x_r
    assert A3.polytropic_index == 1.0
    dt, sub, n = 0.25, 100, round(3000 / 0.25)
    t = np.arange(n + 1) * dt
    cv, p1, p2 = dgen_sines(t)
    prm = mdl.pack_params(A3)[None, :]
    state = mdl.initial_state(A3)[None, :]
    nf = len(DAMADICS_FAULTS)  # the kernel's fault vector: one element per row of the table
    zeros, never = np.zeros((1, nf)), np.full((1, nf), np.inf)
    out = np.empty((1, mdl.N_OUT, n))
    rows = [np.ascontiguousarray(a[None, :]) for a in (cv, p1, p2, np.full(n + 1, 43.0))]
    mdl.run(prm, *rows, True, np.zeros((1, 0)), zeros, zeros, zeros, never, 0.0, dt, sub,
            state, out)  # fmt: skip
    s = state[0]
    volume = A3.dead_volume_m3 + A3.diaphragm_area_m2 * s[mdl.S_XR]
    gas_law_mass = s[mdl.S_PABS] * volume / (R_AIR * A3.air_temperature_k)
    # with the volume from the stem the mass was 0.9 % off after these 3000 s (30 CV periods)
    assert abs(s[mdl.S_M] / gas_law_mass - 1.0) < 1e-3
