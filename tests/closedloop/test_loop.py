"""The closed-loop simulator: known answers of the loop, its controller and its process."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.closedloop import (
    Actuator,
    LoadDisturbance,
    ManualStretches,
    PIDController,
    Process,
    SetpointSchedule,
    damadics_valve,
    paper_valve,
    process_preset,
    simulate_loop,
    tuned_pi,
)
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate
from valvewatch.valve.damadics import simulate_actuator

MANUAL = ManualStretches(always=True)
FLAT = SetpointSchedule(interval_s=None)


def _open_loop(op, valve, dt=0.1):
    return simulate_loop(op.size * dt, dt=dt, valve=valve, manual=MANUAL, manual_op=op,
                         setpoint=FLAT, rng=0)  # fmt: skip


FAULTS = [
    (),
    (FaultSpec("friction", 0.10, 300, 400),),
    (FaultSpec("pressure_offset", -5.0), FaultSpec("sensor_bias", 0.02, 500)),
    (FaultSpec("pressure_offset", 8.0, 0, 100), FaultSpec("friction", 0.02, 50)),
]


@pytest.mark.parametrize("faults", FAULTS)
@pytest.mark.parametrize(("ts", "tc", "f", "dt"), [(2.0, 1.0, 0.05, 0.1), (5.0, 0.3, 0.12, 0.5)])
def test_open_loop_in_manual_equals_the_valve_simulator_to_the_bit(faults, ts, tc, f, dt):
    params = ValveParams(stroke_time_s=ts, time_constant_s=tc, friction=f)
    op = 100 * band_limited_uniform(1500, min_hold=2, max_hold=40, rng=7)
    rec = _open_loop(op, paper_valve(params, faults), dt)
    assert np.array_equal(rec.op, op)
    assert np.array_equal(rec.position, simulate(op / 100.0, params, dt=dt, faults=faults))
    assert np.array_equal(rec.pressure_kpa, 20.0 + 80.0 * (op / 100.0))


@settings(max_examples=25, deadline=None)
@given(
    levels=st.lists(st.floats(0, 100), min_size=2, max_size=30),
    hold=st.integers(1, 20),
    friction=st.floats(0, 0.3),
)
def test_open_loop_equality_holds_for_any_held_output(levels, hold, friction):
    op = np.repeat(np.array(levels), hold)
    params = ValveParams(friction=friction)
    rec = _open_loop(op, paper_valve(params))
    assert np.array_equal(rec.position, simulate(op / 100.0, params))
    assert np.all((rec.trace.position >= 0) & (rec.trace.position <= 1))


def test_damadics_in_manual_equals_its_own_simulator():
    op = 100 * band_limited_uniform(300, min_hold=5, max_hold=60, rng=3)
    rec = _open_loop(op, damadics_valve("A3"), dt=0.5)
    ref = simulate_actuator(op / 100.0, 3.5e6, 2.6e6, 43.0, dt=0.5, noise=False)
    assert np.array_equal(rec.trace.position, ref.x)
    assert np.array_equal(rec.position, ref.x_meas)


def test_integrating_level_holds_at_balance_and_ramps_off_it():
    level = Process("integrating", gain=0.02, time_constant_s=0.0, dead_time_s=0.0, bias=40.0)
    valve = paper_valve(ValveParams(friction=0.0))
    rec = simulate_loop(100.0, dt=0.1, process=level, valve=valve, manual=MANUAL,
                        manual_op=np.full(1000, 40.0), setpoint=FLAT)  # fmt: skip
    assert np.allclose(rec.pv, 50.0, atol=1e-12)  # at rest at the balance input
    rec = simulate_loop(100.0, dt=0.1, process=level, valve=valve, manual=MANUAL,
                        manual_op=np.full(1000, 60.0), setpoint=FLAT)  # fmt: skip
    # the valve starts at rest at 60 %: the level rises by K (60 - 40) % per second
    assert rec.pv[-1] - rec.pv[0] == pytest.approx(0.02 * 20.0 * 99.9, rel=1e-9)


def test_integrating_level_in_auto_settles_at_the_setpoint_with_the_valve_at_balance():
    level = Process("integrating", gain=0.01, time_constant_s=1.0, dead_time_s=1.0, bias=35.0)
    sp = SetpointSchedule(start=50.0, interval_s=None, times_s=(60.0,), values=(60.0,))
    rec = simulate_loop(1500.0, process=level, valve=paper_valve(ValveParams(friction=0.0)),
                        setpoint=sp, load=LoadDisturbance(step_times_s=(700.0,),
                                                          step_sizes=(-5.0,)))  # fmt: skip
    tail = slice(-1000, None)
    assert np.allclose(rec.pv[tail], 60.0, atol=0.02)
    # with a load of -5 % the input that balances the outflow is 35 %: the valve at 40 %
    assert np.allclose(100 * rec.trace.position[tail], 40.0, atol=0.05)


def test_pi_loop_tracks_a_setpoint_step_and_settles():
    proc = process_preset("fopdt")
    sp = SetpointSchedule(start=50.0, interval_s=None, times_s=(20.0,), values=(60.0,))
    rec = simulate_loop(400.0, process=proc, valve=paper_valve(ValveParams(friction=0.0)),
                        setpoint=sp)  # fmt: skip
    t = rec.time_s
    assert np.all(np.abs(rec.pv[t < 20] - 50.0) < 1e-9)
    settled = t > 200
    assert np.max(np.abs(rec.pv[settled] - 60.0)) < 0.05
    assert np.max(rec.pv) < 60.0 + 0.25 * 10.0  # overshoot below 25 % of the step
    # the PV passes half of the step within a few closed-loop time constants (tau_c = 6 s)
    assert t[np.argmax(rec.pv > 55.0)] < 20.0 + 40.0


def test_friction_makes_the_loop_hunt_but_it_stays_near_the_setpoint():
    rec = simulate_loop(1800.0, valve=paper_valve(ValveParams(friction=0.05)),
                        setpoint=FLAT, load=LoadDisturbance(walk_std=0.1), rng=4)  # fmt: skip
    err = rec.pv - rec.sp
    assert np.sqrt(np.mean(err**2)) < 3.0
    moves = np.abs(np.diff(rec.trace.position)) > 0
    assert 0.02 < moves.mean() < 0.9  # stick and slip: the stem stands still, then jumps


def test_first_order_process_step_response_is_exact():
    proc = Process("first_order", gain=2.0, time_constant_s=5.0, dead_time_s=1.0, bias=10.0)
    valve = paper_valve(ValveParams(friction=0.0, stroke_time_s=1e-3, time_constant_s=1e-4))
    op = np.r_[np.full(10, 20.0), np.full(990, 30.0)]
    rec = simulate_loop(100.0, dt=0.1, process=proc, valve=valve, manual=MANUAL, manual_op=op,
                        setpoint=SetpointSchedule(start=50.0, interval_s=None))  # fmt: skip
    # the valve follows at once (Tc 1e-4 s): the input steps from 20 % to 30 % over sample 10,
    # whose mean position is half-way (the stem moves at the sample's start)
    pos = rec.trace.position
    assert pos[10] == pytest.approx(0.2) and pos[11] == pytest.approx(0.3)
    v = 50.0 * (pos[:-1] + pos[1:])
    a = math.exp(-0.1 / 5.0)
    x = 2.0 * 20.0
    expect = [10.0 + x]
    for k in range(999):
        vd = v[k - 10] if k >= 10 else 20.0
        x = a * x + (1 - a) * 2.0 * vd
        expect.append(10.0 + x)
    assert np.allclose(rec.pv, expect, rtol=0, atol=1e-9)


def test_direct_and_reverse_action_have_opposite_signs():
    c = PIDController(gain=2.0, integral_time_s=math.inf)
    d = PIDController(gain=2.0, integral_time_s=math.inf, action="direct")
    assert c.vector()[4] == 1.0 and d.vector()[4] == -1.0
    neg = Process("first_order", gain=-1.0, time_constant_s=10.0, dead_time_s=0.5, bias=100.0)
    assert tuned_pi(neg).action == "direct"
    sp = SetpointSchedule(start=50.0, interval_s=None, times_s=(10.0,), values=(55.0,))
    rec = simulate_loop(300.0, process=neg, valve=paper_valve(ValveParams(friction=0.0)),
                        setpoint=sp)  # fmt: skip
    assert abs(rec.pv[-1] - 55.0) < 0.05 and rec.op[-1] < 50.0  # closes the valve to rise


def test_anti_windup_recovers_faster_after_saturation():
    proc = Process("first_order", gain=1.0, time_constant_s=10.0, dead_time_s=1.0)
    sp = SetpointSchedule(start=50.0, interval_s=None, times_s=(10.0, 110.0), values=(120.0, 50.0))
    valve = paper_valve(ValveParams(friction=0.0))
    runs = {}
    for aw in (True, False):
        ctrl = PIDController(gain=2.0, integral_time_s=10.0, anti_windup=aw)
        runs[aw] = simulate_loop(300.0, process=proc, valve=valve, controller=ctrl, setpoint=sp)
    for rec in runs.values():
        assert rec.op.max() == 100.0 and rec.op.min() >= 0.0
    t = runs[True].time_s

    def back(r):  # first time after the setpoint returns that the PV is within 1 % of it
        return t[(t > 110) & (np.abs(r.pv - 50.0) < 1.0)][0]

    assert back(runs[True]) + 20.0 < back(runs[False])


def test_manual_stretch_holds_the_output_and_returns_bumplessly():
    manual = ManualStretches(stretches_s=((100.0, 200.0),))
    rec = simulate_loop(400.0, manual=manual, load=LoadDisturbance(walk_std=0.3), rng=2)
    inside = (rec.time_s >= 100.0) & (rec.time_s < 200.0)
    assert np.all(rec.mode[inside] == 0) and np.all(rec.mode[~inside] == 1)
    assert np.all(rec.op[inside] == rec.op[np.argmax(inside)])
    k = np.flatnonzero(inside)[-1]
    assert abs(rec.op[k + 1] - rec.op[k]) < 1.0  # no bump on the return to auto
    assert "mode" in rec.columns()


def test_pid_derivative_on_measurement():
    ctrl = PIDController(gain=1.0, integral_time_s=math.inf, derivative_time_s=5.0,
                         derivative_filter=1e6)  # fmt: skip
    sp = SetpointSchedule(start=50.0, interval_s=None, times_s=(10.0,), values=(60.0,))
    proc = Process(time_constant_s=1000.0, dead_time_s=0.0)
    valve = paper_valve(ValveParams(friction=0.0))
    rec = simulate_loop(20.0, process=proc, controller=ctrl, setpoint=sp, valve=valve)
    k = round(10.0 / 0.1)
    assert rec.op[k] - rec.op[k - 1] == pytest.approx(10.0, abs=1e-6)  # no derivative kick


@numba.njit
def _follow(state, prm, u, k, dt):  # a valve that is where it is told, one sample late
    y = state[0]
    state[0] = u
    return y, y + prm[0], state[0]


def test_any_actuator_plugs_in():
    def prepare(u0, dt):
        return np.array([0.01]), np.array([u0])

    act = Actuator("follower", _follow, prepare, "follows its input")
    op = 100 * band_limited_uniform(200, rng=1)
    rec = _open_loop(op, act)
    assert np.array_equal(rec.trace.position[1:], op[:-1] / 100.0)
    assert np.allclose(rec.position, rec.trace.position + 0.01)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ParameterError, match="duration_s"):
        simulate_loop(0.05)
    with pytest.raises(ParameterError, match="manual_op"):
        simulate_loop(10.0, manual=MANUAL, manual_op=np.zeros(3))
    with pytest.raises(ParameterError, match="loop_type"):
        simulate_loop(10.0, process="boiler")
    with pytest.raises(ParameterError, match="gain"):
        PIDController(gain=-1.0)
    with pytest.raises(ParameterError, match="interval_s"):
        SetpointSchedule(interval_s=(10.0, 5.0))
    with pytest.raises(ParameterError, match="channel"):
        paper_valve(faults=[FaultSpec("pressure_offset", -5.0), FaultSpec("pressure_offset", 2.0)])
