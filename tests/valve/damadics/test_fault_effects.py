"""Each DAMADICS fault changes the actuator as its DABLib table says (direction and size)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from valvewatch.valve.damadics import A3, DAMADICS_FAULT_KINDS, ActuatorFault, simulate_actuator

P1, P2, T1 = 3.5e6, 2.6e6, 43.0
N, T_FAULT = 120, 60.0


def pair(kind, strength, cv=0.5, **fault_kw):
    """Healthy and faulty runs at constant CV; the fault starts at 60 s."""

    def run(faults):
        return simulate_actuator(np.full(N, cv), P1, P2, T1, noise=False, faults=faults)

    return run([]), run([ActuatorFault(kind, strength, T_FAULT, **fault_kw)])


def last(a):
    return float(a[-1])


def vapour(t):
    return 10 ** (-2141 / (t + 273.15) + 10.7167)


def rc(p):
    xs = [0, 1723763, 3447527, 6895055, 13790111, 17237639, 20685166]
    return float(np.interp(p, xs, [0.94, 0.87, 0.84, 0.79, 0.75, 0.725, 0.685]))


def test_every_fault_is_covered_here():
    names = {n for n in globals() if n.startswith("test_f")}
    assert {f"test_{k}" for k in DAMADICS_FAULT_KINDS} <= {n.split("_")[0] + "_" +
            n.split("_")[1] for n in names}  # fmt: skip


def test_f1_clogging_bounds_the_travel():
    h, f = pair("f1", 0.5, cv=0.8)
    assert last(h.x) > 0.8
    assert last(f.x) == pytest.approx(0.5, abs=1e-9)  # Hb = H0 (1 - fs)
    assert h.x[int(T_FAULT) - 1] == pytest.approx(last(h.x))  # healthy before the fault


def test_f2_sedimentation_throttles_the_flow():
    h, f = pair("f2", 0.75)
    # Xf = X + 0.2 fs and Kvr (1 - 0.2 fs): exp(-5 * 0.15) * 0.85 of the flow
    assert last(f.flow_t_per_h) / last(h.flow_t_per_h) == pytest.approx(
        math.exp(-5 * 0.15) * 0.85, rel=1e-3
    )
    assert last(f.x) == pytest.approx(last(h.x), abs=1e-6)


def test_f3_erosion_raises_the_flow():
    h, f = pair("f3", 0.5)
    assert last(f.flow_t_per_h) / last(h.flow_t_per_h) == pytest.approx(
        math.exp(5 * 0.05) * 1.05, rel=1e-3
    )


def test_f4_friction_is_in_test_model():
    # the dead band width and its effect on tracking are tested in test_model.py; at rest
    # (constant CV and pressures) a wider dead band changes nothing
    h, f = pair("f4", 0.5)
    assert last(f.x) == pytest.approx(last(h.x), abs=1e-9)


def test_f5_external_leakage_loses_5_percent():
    h, f = pair("f5", 1.0)
    assert last(f.flow_t_per_h) / last(h.flow_t_per_h) == pytest.approx(0.95, rel=1e-9)


def test_f6_internal_leakage_adds_to_kvr():
    h, f = pair("f6", 1.0, cv=0.9)
    x = last(h.x)
    ratio = (math.exp(-5 * x) + 0.1) / math.exp(-5 * x)
    assert last(f.flow_t_per_h) / last(h.flow_t_per_h) == pytest.approx(ratio, rel=1e-3)


def test_f7_evaporation_heats_the_medium_and_chokes_the_flow():
    h, f = pair("f7", 0.5)
    assert last(f.t1_degc) == pytest.approx(T1 + 200 + 50)
    assert last(f.t1_meas) == 1.0  # beyond the 200 degC transducer range
    assert vapour(last(f.t1_degc)) > P1  # flashing: the inlet is at the vapour pressure
    assert abs(last(f.flow_t_per_h) - last(h.flow_t_per_h)) > 0.1 * last(h.flow_t_per_h)


def test_f8_twisted_rod_is_in_test_model():
    h, f = pair("f8", 0.75)
    assert last(f.x) == pytest.approx(last(h.x), abs=1e-9)


@pytest.mark.parametrize("kind", ["f9", "f10"])
def test_f9_f10_air_leak_is_made_up_by_the_positioner(kind):
    h, f = pair(kind, 1.0 if kind == "f9" else 0.5)
    # the leak 0.1 fs 2e-6 sqrt(Ps) kg/s needs a positive E/P output: the controller output
    # leaves the E/P dead zone (> 0.46) and the stem settles a little short of its set point
    assert last(h.ep) == pytest.approx(-0.04, abs=1e-6)
    assert last(f.ep) > 0.46
    assert 0.001 < last(h.x) - last(f.x) < 0.01


def test_f10_perforation_halves_the_area_so_doubles_the_pressure():
    h, f = pair("f10", 0.5)
    assert last(f.ps_pa) / last(h.ps_pa) == pytest.approx(2.0, rel=0.02)


def test_f11_spring_fault_is_in_test_model():
    h, f = pair("f11", 0.75)
    assert last(f.ps_pa) < 0.75 * last(h.ps_pa)


def stroke_open_time(faults):
    dt = 0.01
    cv = np.r_[np.ones(100), np.zeros(int(60 / dt))]
    r = simulate_actuator(cv, P1, P1, T1, dt=dt, noise=False, faults=faults, settle_s=200.0)
    t = r.time_s
    return t[np.nonzero(r.x <= 0.1)[0][0]] - t[np.nonzero(r.x <= 0.9)[0][0]]


def test_f12_ep_fault_scales_the_air_valve():
    # benchmark direction -1: CVP (1 + fs); venting runs at 0.55 (1 + 0.75) instead of 0.55
    base = stroke_open_time([])
    faster = stroke_open_time([ActuatorFault("f12", 0.75)])
    assert faster / base == pytest.approx(1 / 1.75, rel=0.03)
    slower = stroke_open_time([ActuatorFault("f12", 0.5, direction=1)])
    assert slower / base == pytest.approx(1 / 0.5, rel=0.03)


def test_f13_position_sensor_fault_moves_the_real_stem():
    h, f = pair("f13", 0.5)
    # the positioner keeps the faulty reading Xm = X (1 + 1.25 fs) at the set point
    assert last(f.x_meas) == pytest.approx(last(h.x_meas), abs=1e-3)
    assert last(f.x) == pytest.approx(last(h.x) / 1.625, abs=2e-3)
    assert last(f.flow_t_per_h) > 2 * last(h.flow_t_per_h)


def test_f14_pressure_sensor_fault_only_in_the_measurement():
    h, f = pair("f14", 0.5)
    assert last(f.ps_pa) == last(h.ps_pa)
    assert last(f.ps_meas) == pytest.approx(1.5 * last(h.ps_pa) / A3.chamber_range_pa)


def test_f15_feedback_backlash_makes_the_positioner_overshoot():
    cv = np.r_[np.full(60, 0.5), np.full(60, 0.6)]
    f = simulate_actuator(cv, P1, P2, T1, noise=False, faults=[ActuatorFault("f15", 0.75, 30.0)])
    # on the way up the feedback lags by half the dead band, 0.375 of the stroke
    assert last(f.x) == pytest.approx(0.6 + 0.375, abs=0.03)


def dgen_runs(faults):
    t = np.arange(600.0)
    cv = 0.5 + 0.25 * np.sin(2 * np.pi * 0.01 * t)
    p1 = 3.5e6 + 175000 * np.sin(2 * np.pi * 0.1 * t)
    p2 = 2.6e6 + 26000 * np.sin(2 * t)
    return simulate_actuator(cv, p1, p2, T1, noise=False, faults=faults)


def test_f16_supply_pressure_drop():
    h = dgen_runs([])
    errs = []
    for s in (0.25, 0.75):
        f = dgen_runs([ActuatorFault("f16", s, 300.0)])
        assert last(f.pz_pa) == pytest.approx(A3.supply_pa * (1 - s))
        errs.append(np.sqrt(np.mean((f.x[400:] - h.x[400:]) ** 2)))
    assert errs[0] < 0.01 < 0.05 < errs[1]  # 450 kPa still strokes; 150 kPa cannot close
    # below the positioner's minimum supply (120 kPa) no air reaches the chamber: it empties
    # through the E/P stage and the fail-open valve opens
    f = dgen_runs([ActuatorFault("f16", 0.85, 300.0)])
    assert np.max(f.x[500:]) < 0.02


def test_f17_pressure_drop_across_the_valve_chokes_the_flow():
    h, f = pair("f17", 0.75)
    assert last(f.p2_pa) == pytest.approx(0.25 * P2)
    km = 0.725 - 0.55 * (last(h.x) - 0.5)  # Km between X = 50 and 60 %
    dp_allow = km * (P1 - rc(P1) * vapour(T1))
    assert (P1 - 0.25 * P2) > dp_allow  # choked
    ratio = math.sqrt(dp_allow / (P1 - P2))
    assert last(f.flow_t_per_h) / last(h.flow_t_per_h) == pytest.approx(ratio, rel=2e-3)


def test_f18_bypass_adds_its_own_flow():
    h, f = pair("f18", 0.5)
    # Kv_bypass = 19.75 fs; not choked at Xb = 0.5
    added = 0.5 * A3.bypass_kv * 100 * math.sqrt((P1 - P2) * 1e-6 / 1000)
    assert last(f.flow_t_per_h) - last(h.flow_t_per_h) == pytest.approx(added, rel=1e-6)
    assert last(f.x) == last(h.x)


def test_f19_flow_sensor_fault_only_in_the_measurement():
    h, f = pair("f19", 0.5, cv=0.8)
    assert last(f.flow_t_per_h) == last(h.flow_t_per_h)
    assert last(f.flow_meas) == pytest.approx(1.5 * last(h.flow_meas))


def test_incipient_fault_grows_with_its_ramp():
    # f18 ramping over 40 s from 60 s: the added flow is proportional to the strength
    h = simulate_actuator(np.full(N, 0.5), P1, P2, T1, noise=False)
    f = simulate_actuator(
        np.full(N, 0.5),
        P1,
        P2,
        T1,
        noise=False,
        faults=[ActuatorFault("f18", 1.0, 60.0, "incipient", ramp_s=40.0)],
    )
    added = f.flow_t_per_h - h.flow_t_per_h
    np.testing.assert_allclose(added[70] / added[100], 0.25, rtol=1e-6)
    assert added[59] == 0.0
    np.testing.assert_allclose(f.fault_strength("f18")[[60, 80, 100, 119]], [0, 0.5, 1, 1])


def test_dablib_example_i_stone_in_the_seat():
    # DABLib Example I: CV 0.5, then 1 from 25 s; f2 at full strength from 15 s (a stone in
    # the valve seat); P1 3.5 MPa, P2 2.6 MPa, 20 degC; the actuator starts open and vented.
    # The flow drops at once and the valve can no longer close fully.
    cv = np.r_[np.full(25, 0.5), np.ones(25)]
    r = simulate_actuator(cv, P1, P2, 20.0, noise=False, settle_s=0.0,
                          faults=[ActuatorFault("f2", 1.0, 15.0)])  # fmt: skip
    assert r.flow_t_per_h[15] / r.flow_t_per_h[14] == pytest.approx(math.exp(-1.0) * 0.8, rel=0.01)
    assert r.x[-1] == pytest.approx(0.8, abs=1e-9)  # Hb = 0.8 of the stroke
    assert r.cv[-1] - r.x_meas[-1] == pytest.approx(0.2, abs=1e-9)  # the control error stays
