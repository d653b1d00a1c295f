"""The DAMADICS actuator model: steady states, stroke times, friction, spring, consistency."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from valvewatch import ParameterError
from valvewatch.valve.damadics import (
    A1,
    A3,
    DAMADICS_FAULTS,
    NOISE_STD,
    ActuatorFault,
    simulate_actuator,
)
from valvewatch.valve.damadics import _model as mdl

NF = len(DAMADICS_FAULTS)  # the kernel's fault vector: one element per row of the table
P1, P2, T1 = 3.5e6, 2.6e6, 43.0  # DGen's mean inlet/outlet pressures and water temperature


def lever_position(pv: float) -> float:
    """Stem position whose potentiometer reading is ``pv`` (lever = stroke, 60 deg span)."""
    return 0.5 + math.sin(math.radians((pv - 0.5) * 60.0))


def km_main(x: float) -> float:
    xs = [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 99, 100]
    ys = [1.00, 0.95, 0.90, 0.85, 0.785, 0.725, 0.67, 0.61, 0.555, 0.5, 0.45, 0.40]
    return float(np.interp(100 * x, xs, ys))


def density(t: float, p: float) -> float:
    rho0 = 1000 - (((t - 4) ** 2) / 503570) * (t + 283) * 1000 / (t + 67.2)  # t < 30 degC: no
    if t >= 30:
        rho0 = 1000 - (((t - 4) ** 2 / 466700) * (t + 273) * 1000 * (350 - t)) / (
            (t + 67) * (365 - t)
        )
    c = np.interp(t, [0, 10, 20, 50, 110], [5.26e-10, 5.02e-10, 4.81e-10, 4.69e-10, 4.42e-10])
    return rho0 / (1 - c * p)


def steady(cv: float, p1: float = P1, p2: float = P2, **kw) -> object:
    return simulate_actuator(np.full(90, cv), p1, p2, T1, noise=False, **kw)


@pytest.mark.parametrize("cv", [0.2, 0.5, 0.8])
def test_steady_position_follows_the_positioner_lever(cv):
    r = steady(cv)
    # at rest the E/P output is zero: CVI = -0.04 (the characteristic's zero), so the
    # positioner holds PV = SP + 0.04 / 100 and X is the lever's position for that PV
    assert r.ep[-1] == pytest.approx(-0.04, abs=1e-6)
    assert r.x[-1] == pytest.approx(lever_position(cv + 0.0004), abs=1e-6)
    assert np.ptp(r.x[-30:]) < 1e-9  # at rest


@pytest.mark.parametrize("cv", [0.3, 0.6])
def test_steady_chamber_pressure_balances_spring_and_flow_force(cv):
    r = steady(cv)
    x = r.x[-1] * A3.stroke_m
    fvc = (P1 - P2) / km_main(r.x[-1]) * math.pi * A3.plug_diameter_m**2 / 4
    ps = (A3.spring_n_per_m * (x + A3.spring_preload_m) + fvc - 2 * 9.81) / A3.diaphragm_area_m2
    assert r.ps_pa[-1] == pytest.approx(ps, rel=1e-4)


@pytest.mark.parametrize("cv", [0.1, 0.5, 0.9])
def test_bench_set_without_flow_force(cv):
    r = steady(cv, p1=P1, p2=P1)  # no pressure drop: no flow, no flow force
    lo, hi = A3.bench_set_pa
    assert r.flow_t_per_h[-1] == 0.0
    assert r.ps_pa[-1] == pytest.approx(lo + (hi - lo) * r.x[-1], rel=1e-4)


@pytest.mark.parametrize("cv", [0.3, 0.7])
def test_steady_flow_is_the_equal_percentage_sizing_equation(cv):
    r = steady(cv)
    x = r.x[-1]
    rho = density(T1, P1)
    q = 100 * A3.kv * math.exp(-5 * x) * math.sqrt((P1 - P2) * 1e-6 / rho)  # m^3/h
    assert r.flow_t_per_h[-1] == pytest.approx(q * rho / 1000, rel=1e-6)


def stroke_quadrature(act, closing: bool, a: float = 0.1, b: float = 0.9) -> float:
    """Quasi-static 10..90 % stroke time from the chamber's mass balance (no flow force).

    Isothermal air (n = 1): ``p_abs V = m R T0``; at rest the chamber pressure balances the
    spring, ``Ps = (k (x + x0) - m g) / Ae``; the positioner saturates the E/P stage, so
    ``dm/dt = c sqrt(Pz - Ps)`` when filling and ``-0.55 c sqrt(Ps)`` when venting.
    """
    s, ae, k = act.stroke_m, act.diaphragm_area_m2, act.spring_n_per_m
    rt = 287.0 * act.air_temperature_k

    def ps(x):
        return (k * (x * s + act.spring_preload_m) - act.moving_mass_kg * 9.81) / ae

    def dm_dx(x):  # d/dx of (p_abs V) / (R T0)
        v = act.dead_volume_m3 + ae * x * s
        return ((k * s / ae) * v + (ps(x) + act.atmospheric_pa) * ae * s) / rt

    def rate(x):
        c = act.air_flow_coefficient
        return c * math.sqrt(act.supply_pa - ps(x)) if closing else 0.55 * c * math.sqrt(ps(x))

    return quad(lambda x: dm_dx(x) / rate(x), a, b)[0]


def crossing_time(t, y, level, rising):
    idx = np.nonzero(y >= level if rising else y <= level)[0]
    return t[idx[0]]


@pytest.mark.parametrize("act", [A3, A1])
def test_stroke_times_match_the_mass_balance(act):
    dt = 0.01
    cv = np.r_[np.zeros(1000), np.ones(int(200 / dt))]
    r = simulate_actuator(cv, P1, P1, T1, actuator=act, dt=dt, noise=False)
    t = r.time_s
    close = crossing_time(t, r.x, 0.9, True) - crossing_time(t, r.x, 0.1, True)
    assert close == pytest.approx(stroke_quadrature(act, True), rel=0.03)
    cv = np.r_[np.ones(1000), np.zeros(int(300 / dt))]
    r = simulate_actuator(cv, P1, P1, T1, actuator=act, dt=dt, noise=False, settle_s=200.0)
    t = r.time_s
    opening = crossing_time(t, r.x, 0.1, False) - crossing_time(t, r.x, 0.9, False)
    assert opening == pytest.approx(stroke_quadrature(act, False), rel=0.03)
    # DABLib's E/P stage vents at 0.55 of its filling capacity: opening is slower
    assert opening > close


def kernel_state(cv_path, faults=(), act=A3):
    """Run the kernel through a piecewise-constant CV and return its final state."""
    dt, sub = 1.0, 400
    n = len(cv_path)
    cv = np.array([[*cv_path, cv_path[-1]]], dtype=float)
    p1 = np.full((1, n + 1), P1)
    p2 = np.full((1, n + 1), P2)
    t1 = np.full((1, n + 1), T1)
    val, start, ramp, stop = (np.zeros((1, NF)), np.zeros((1, NF)), np.zeros((1, NF)),
                              np.full((1, NF), np.inf))  # fmt: skip
    for kind, value in faults:
        val[0, int(kind[1:]) - 1] = value
    state = mdl.initial_state(act)[None, :].copy()
    out = np.empty((1, mdl.N_OUT, n))
    mdl.run(mdl.pack_params(act)[None, :], cv, p1, p2, t1, False, np.zeros((1, 0)), val,
            start, ramp, stop, 0.0, dt, sub, state, out)  # fmt: skip
    return state[0], out[0]


@pytest.mark.parametrize(("f4", "width"), [(0.0, 0.01), (0.1, 0.11), (-1.0, 0.0)])
def test_friction_dead_band_width(f4, width):
    # the rod drives the stem through a dead band of width Db = stroke (0.01 + f4):
    # approached from below the rod leads the stem by Db/2, from above it trails by Db/2
    faults = [("f4", f4)] if f4 else []
    up, _ = kernel_state([0.2] * 40 + [0.6] * 40, faults)
    down, _ = kernel_state([0.9] * 40 + [0.6] * 40, faults)
    s = A3.stroke_m
    lead_up = (up[mdl.S_XR] - up[mdl.S_XPREV]) / s
    lead_down = (down[mdl.S_XR] - down[mdl.S_XPREV]) / s
    assert lead_up == pytest.approx(width / 2, abs=2e-4)
    assert lead_down == pytest.approx(-width / 2, abs=2e-4)


def test_twisted_rod_widens_the_dead_band_towards_the_open_position():
    # f8: Db = Db0 (1 + 0.5 f (1 - X)); at X = 0.2 with f = 1: 1.4 % of the stroke
    up, _ = kernel_state([0.0] * 40 + [0.2] * 40, [("f8", 1.0)])
    x = up[mdl.S_XPREV] / A3.stroke_m
    lead = (up[mdl.S_XR] - up[mdl.S_XPREV]) / A3.stroke_m
    assert lead == pytest.approx(0.5 * 0.01 * (1 + 0.5 * (1 - x)), abs=2e-4)


def test_friction_worsens_tracking_under_pressure_disturbances():
    # DGen's inlet pressure swings (0.1 Hz) push the plug back and forth; a wider dead band
    # makes every reversal cost travel of the rod, so the stem strays further from CV
    cv, p1, p2 = dgen(600)
    x0 = simulate_actuator(cv, p1, p2, T1, noise=False).x[300:]
    errs = []
    for f4 in (0.0, 0.1, 0.25, 0.5):
        faults = [ActuatorFault("f4", f4)] if f4 else []
        x = simulate_actuator(cv, p1, p2, T1, noise=False, faults=faults).x[300:]
        errs.append(float(np.sqrt(np.mean((x - x0) ** 2))))
    assert errs[0] == 0.0
    assert min(errs[1:]) > 0.02


def test_spring_fault_lowers_the_holding_pressure_by_the_spring_share():
    a = steady(0.5)
    b = steady(0.5, faults=[ActuatorFault("f11", 0.75)])
    x = a.x[-1] * A3.stroke_m
    drop = 0.75 * A3.spring_n_per_m * (x + A3.spring_preload_m) / A3.diaphragm_area_m2
    assert b.x[-1] == pytest.approx(a.x[-1], abs=1e-9)
    assert a.ps_pa[-1] - b.ps_pa[-1] == pytest.approx(drop, rel=1e-4)


def dgen(n, dt=1.0):
    t = np.arange(n) * dt
    cv = 0.5 + 0.25 * np.sin(2 * np.pi * 0.01 * t)
    p1 = 3.5e6 + 175000 * np.sin(2 * np.pi * 0.1 * t)
    p2 = 2.6e6 + 26000 * np.sin(2 * t)
    return cv, p1, p2


def test_batch_equals_single():
    cv, p1, p2 = dgen(300)
    rows = [
        ("A3", []),
        ("A1", [ActuatorFault("f16", 0.5, 100.0)]),
        ("A3", [ActuatorFault("f4", 1.0, 50.0, "incipient", ramp_s=200.0)]),
    ]
    cvb = np.stack([cv, cv[::-1], cv])
    batch = simulate_actuator(cvb, p1, p2, T1, actuator=[a for a, _ in rows],
                              faults=[f for _, f in rows], noise=False)  # fmt: skip
    for i, (a, f) in enumerate(rows):
        one = simulate_actuator(cvb[i], p1, p2, T1, actuator=a, faults=f, noise=False)
        np.testing.assert_array_equal(batch.x[i], one.x)
        np.testing.assert_array_equal(batch.flow_meas[i], one.flow_meas)
        np.testing.assert_array_equal(batch.ps_pa[i], one.ps_pa)


def test_decimation_is_sampling_of_the_fine_output():
    cv, p1, p2 = dgen(120)
    faults = [ActuatorFault("f18", 0.5, 40.0), ActuatorFault("f13", 0.2, 30.0, "incipient",
                                                              ramp_s=60.0)]  # fmt: skip
    coarse = simulate_actuator(cv, p1, p2, T1, dt=1.0, noise=False, faults=faults)
    fine = simulate_actuator(np.repeat(cv, 20), np.repeat(p1, 20), np.repeat(p2, 20), T1,
                             dt=0.05, noise=False, faults=faults)  # fmt: skip
    np.testing.assert_array_equal(coarse.x, fine.x[::20])
    np.testing.assert_array_equal(coarse.flow_t_per_h, fine.flow_t_per_h[::20])
    np.testing.assert_array_equal(coarse.x_meas, fine.x_meas[::20])


def test_halving_the_internal_step_changes_little():
    cv, p1, p2 = dgen(200)
    a = simulate_actuator(cv, p1, p2, T1, noise=False)
    b = simulate_actuator(cv, p1, p2, T1, noise=False, internal_dt=0.00125)
    assert np.max(np.abs(a.x - b.x)) < 0.02
    assert np.sqrt(np.mean((a.x - b.x) ** 2)) < 0.003


def test_noise_on_measurements_only_and_reproducible():
    cv, p1, p2 = dgen(2000)
    clean = simulate_actuator(cv, p1, p2, T1, noise=False)
    a = simulate_actuator(cv, p1, p2, T1, rng=7)
    b = simulate_actuator(cv, p1, p2, T1, rng=7)
    np.testing.assert_array_equal(a.x_meas, b.x_meas)
    resid = a.p1_meas - clean.p1_meas  # P1' stays inside its range: no clipping
    assert np.std(resid) == pytest.approx(NOISE_STD, rel=0.1)
    assert abs(np.mean(resid)) < 3 * NOISE_STD / math.sqrt(resid.size)
    # CV is disturbed at the actuator's input: the stem moves slightly differently
    assert 0 < np.max(np.abs(a.x - clean.x)) < 0.02
    np.testing.assert_array_equal(clean.x_meas, np.clip(clean.x, 0, 1))


@settings(max_examples=12, deadline=None)
@given(st.lists(st.floats(-0.2, 1.2), min_size=5, max_size=40), st.integers(0, 2**31 - 1))
def test_outputs_stay_physical(levels, seed):
    cv = np.repeat(np.array(levels), 3)
    r = simulate_actuator(cv, P1, P2, T1, rng=seed, settle_s=0.0)
    assert np.all((r.x >= 0) & (r.x <= 1))
    assert np.all(r.flow_t_per_h >= 0)
    assert np.all((r.ps_pa >= -A3.atmospheric_pa) & (r.ps_pa <= A3.supply_pa + 1))
    assert np.all((r.ep >= -1) & (r.ep <= 1))
    for m in (r.x_meas, r.flow_meas, r.ps_meas, r.pz_meas, r.ep_meas, r.t1_meas):
        assert np.all((m >= 0) & (m <= 1))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": 0.001}, "'dt'"),
        ({"internal_dt": -1.0}, "'internal_dt'"),
        ({"actuator": "A9"}, "'actuator'"),
        ({"interpolation": "cubic"}, "'interpolation'"),
        ({"faults": [ActuatorFault("f1", 0.1), ActuatorFault("f1", 0.2)]}, "same kind"),
        ({"settle_s": -1.0}, "'settle_s'"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        simulate_actuator(np.full(5, 0.5), P1, P2, T1, **kwargs)


def test_bad_signal_shapes():
    with pytest.raises(ParameterError, match="'p1'"):
        simulate_actuator(np.full(5, 0.5), np.ones(4), P2, T1)
    with pytest.raises(ParameterError, match="'cv'"):
        simulate_actuator(np.array([0.5, np.nan]), P1, P2, T1)


def test_linear_interpolation_equals_a_finely_held_ramp():
    # From File style: the inputs ramp linearly between samples; the same ramp held at the
    # internal step is the same input
    cv = np.linspace(0.3, 0.7, 41)
    lin = simulate_actuator(cv, P1, P2, T1, noise=False, interpolation="linear")
    fine_cv = np.interp(np.arange(0, 40, 0.0025), np.arange(41.0), cv)
    fine = simulate_actuator(np.r_[fine_cv, cv[-1]], P1, P2, T1, noise=False, dt=0.0025)
    np.testing.assert_allclose(lin.x, fine.x[::400], atol=1e-12)
    held = simulate_actuator(cv, P1, P2, T1, noise=False)
    assert np.max(np.abs(held.x - lin.x)) > 1e-3  # holding is a different input


def test_fault_strength_on_the_response():
    f = ActuatorFault("f13", 0.5, 10.0, "incipient", ramp_s=20.0)
    r = simulate_actuator(np.full((2, 40), 0.5), P1, P2, T1, noise=False, faults=[[f], []])
    np.testing.assert_allclose(r.fault_strength("f13")[0, [10, 20, 30, 39]], [0, 0.25, 0.5, 0.5])
    assert not r.fault_strength("f13")[1].any()
    assert f.describe() == "f13 0.5 incipient over 20 s from 10 s"
