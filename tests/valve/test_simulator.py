"""The closed-form valve against a fine Euler integration, and its physical properties."""

from __future__ import annotations

import math
from fractions import Fraction

import numba
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.excitation import band_limited_uniform, filtered_uniform
from valvewatch.valve import FaultSpec, ValveParams, quantise, simulate, step


@numba.njit(cache=True)
def _euler(u, y0, ts, tc, f, dt, substeps, f_sched, off_sched):
    """Reference: explicit Euler on the Appendix A ODE, ``substeps`` per sample, clipped."""
    n = u.size
    out = np.empty(n)
    y = y0
    h = dt / substeps
    for k in range(n):
        out[k] = y
        d = u[k] + off_sched[k]
        fk = f + f_sched[k]
        for _ in range(substeps):
            e = d - y
            a = abs(e) - fk
            s = 1.0 if e > 0 else -1.0
            if a <= 0:
                v = 0.0
            elif a > tc / ts:
                v = s / ts
            else:
                v = s * a / tc
            y = min(1.0, max(0.0, y + h * v))
    return out


CASES = [
    # (Ts, Tc, F, dt)
    (2.0, 1.0, 0.05, 0.1),
    (1.0, 0.5, 0.02, 0.05),
    (5.0, 0.8, 0.10, 0.2),
    (0.5, 2.0, 0.0, 0.1),
    (3.0, 0.2, 0.15, 0.5),
]


@pytest.mark.parametrize(("ts", "tc", "f", "dt"), CASES)
@pytest.mark.parametrize("offset_kpa", [0.0, -8.0, 15.0])
def test_closed_form_equals_fine_euler(ts, tc, f, dt, offset_kpa):
    rng = np.random.default_rng(hash((ts, tc, f, dt, offset_kpa)) % 2**32)
    n = 400
    u = band_limited_uniform(n, min_hold=2, max_hold=25, rng=rng)
    if offset_kpa > 0:
        # drive the demand outside 0..1 so that the travel limits are exercised
        u = np.clip(u * 1.3 - 0.15, -0.2, 1.2)
    p = ValveParams(stroke_time_s=ts, time_constant_s=tc, friction=f)
    faults = [FaultSpec("pressure_offset", offset_kpa)] if offset_kpa else []
    y = simulate(u, p, dt=dt, faults=faults, y0=0.3)
    ref = _euler(u, 0.3, ts, tc, f, dt, 4000, np.zeros(n), np.full(n, offset_kpa / 80.0))
    assert np.max(np.abs(y - ref)) < 1e-4


def test_closed_form_equals_euler_with_ramped_faults():
    n = 600
    u = filtered_uniform(n, cutoff=0.05, rng=3)
    p = ValveParams()
    faults = [
        FaultSpec("friction", 0.12, start_sample=100, ramp_samples=200),
        FaultSpec("pressure_offset", -8.0, start_sample=250, ramp_samples=0),
    ]
    y = simulate(u, p, faults=faults)
    k = np.arange(n)
    f_sched = (0.12 - 0.05) * np.clip((k - 100 + 1) / 200, 0, 1) * (k >= 100)
    off_sched = np.where(k >= 250, -8.0 / 80.0, 0.0)
    ref = _euler(u, float(np.clip(u[0], 0, 1)), 2.0, 1.0, 0.05, 0.1, 2000, f_sched, off_sched)
    assert np.max(np.abs(y - ref)) < 1e-4


def test_batch_equals_one_by_one_with_per_valve_parameters():
    rng = np.random.default_rng(5)
    u = np.stack([band_limited_uniform(300, rng=rng) for _ in range(4)])
    params = [ValveParams(friction=f) for f in (0.0, 0.03, 0.05, 0.2)]
    faults = [[], [FaultSpec("pressure_offset", -5.0)], [FaultSpec("friction", 0.1, 50)], []]
    yb = simulate(u, params, faults=faults)
    for i in range(4):
        np.testing.assert_array_equal(yb[i], simulate(u[i], params[i], faults=faults[i]))


def test_timing_convention_and_initial_position():
    u = np.array([0.2, 0.9, 0.9, 0.9])
    y = simulate(u)
    assert y[0] == pytest.approx(0.2)  # first demand
    assert y[1] == pytest.approx(0.2)  # u[0] = y[0] is held over [t0, t1): no motion
    assert y[2] == pytest.approx(0.2 + 0.1 / 2.0)  # u[1] acts from t1: velocity limited
    assert y[2] == step(y[1], u[1])
    assert simulate(np.array([1.5, 1.5]))[0] == 1.0  # clipped initial demand


@pytest.mark.parametrize("offset_kpa", [-2.0, -5.0, 3.0])  # inside and outside the 4 kPa band
def test_an_input_offset_from_sample_0_starts_the_valve_at_rest(offset_kpa):
    # constant demand: the valve starts, and stays, where the offset input puts it
    y = simulate(np.full(200, 0.5), faults=[FaultSpec("pressure_offset", offset_kpa)])
    np.testing.assert_array_equal(y, 0.5 + offset_kpa / 80.0)
    # any input: at rest over the first sample, as without a fault
    u = band_limited_uniform(300, rng=8)
    y = simulate(u, faults=[FaultSpec("pressure_offset", offset_kpa)])
    assert y[0] == np.clip(u[0] + offset_kpa / 80.0, 0, 1) == y[1]


def test_a_ramped_offset_from_sample_0_starts_at_its_first_fraction():
    # a -8 kPa ramp over 10 samples acts with 1/10 of its size over the first sample
    u = np.full(400, 0.5)
    y = simulate(u, faults=[FaultSpec("pressure_offset", -8.0, ramp_samples=10)])
    assert y[0] == 0.5 - 0.1 / 10 == y[1]
    k = np.arange(400)
    off_sched = -0.1 * np.clip((k + 1) / 10, 0, 1)
    ref = _euler(u, 0.49, 2.0, 1.0, 0.05, 0.1, 2000, np.zeros(400), off_sched)
    assert np.max(np.abs(y - ref)) < 1e-4
    assert y[-1] == pytest.approx(0.5 - 0.1 + 0.05, abs=1e-4)  # moved a band short of 0.4
    # an offset that starts later, a friction fault or a sensor bias leave y[0] = u[0]
    for fault in (
        FaultSpec("pressure_offset", -8.0, start_sample=1),
        FaultSpec("friction", 0.2),
        FaultSpec("sensor_bias", 0.02),
    ):
        y = simulate(u, faults=[fault])
        assert y[0] - (0.02 if fault.kind == "sensor_bias" else 0.0) == pytest.approx(0.5)
    # clipped at the travel limits, per valve in a batch
    yb = simulate(np.full((2, 5), 0.98), faults=[[FaultSpec("pressure_offset", 5.0)], []], y0=None)
    np.testing.assert_array_equal(yb[:, 0], [1.0, 0.98])


def test_velocity_limited_stroke_time():
    # a full-range step moves at 1/Ts until it is within Tc/Ts + F of the demand
    y = simulate(np.ones(40), y0=0.0)
    np.testing.assert_allclose(np.diff(y[:10]), 0.1 / 2.0, rtol=1e-12)


def test_first_order_region_is_exponential():
    # start inside the first-order region: |e| - F = 0.3 <= Tc/Ts = 0.5
    p = ValveParams()
    y = simulate(np.full(30, 0.65), p, y0=0.3)
    a = 0.65 - 0.05 - y
    np.testing.assert_allclose(a[1:] / a[:-1], math.exp(-0.1 / 1.0), rtol=1e-12)


def test_measurement_noise_and_quantisation_are_reproducible():
    u = band_limited_uniform(500, rng=1)
    clean = simulate(u)
    a = simulate(u, noise_std=0.01, rng=7)
    b = simulate(u, noise_std=0.01, rng=7)
    np.testing.assert_array_equal(a, b)
    assert 0.008 < np.std(a - clean) < 0.012
    q = simulate(u, adc_bits=8)
    np.testing.assert_allclose(q * 255, np.round(q * 255), atol=1e-9)
    assert np.max(np.abs(q - clean)) <= 0.5 / 255 + 1e-12
    np.testing.assert_array_equal(quantise(np.array([-0.1, 1.2]), 4), [0.0, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": 0.0}, "dt"),
        ({"noise_std": -1.0}, "noise_std"),
        ({"y0": 1.5}, "y0"),
        ({"adc_bits": 0}, "adc_bits"),
        ({"faults": [FaultSpec("friction", 0.1), FaultSpec("friction", 0.2)]}, "same kind"),
    ],
)
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        simulate(np.full(10, 0.5), **kwargs)


def test_bad_input_arrays_are_rejected():
    with pytest.raises(ParameterError, match="'u'"):
        simulate(np.array([0.1, np.nan]))
    with pytest.raises(ParameterError, match="'u'"):
        simulate(np.zeros((2, 2, 2)))
    with pytest.raises(ParameterError, match="params"):
        simulate(np.zeros((3, 5)), [ValveParams()] * 2)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"stroke_time_s": 0.0}, "stroke_time_s"),
        ({"time_constant_s": -1.0}, "time_constant_s"),
        ({"friction": 1.0}, "friction"),
        ({"friction": float("nan")}, "friction"),
        ({"input_high_kpa": 10.0}, "input_high_kpa"),
    ],
)
def test_valve_params_validation(kwargs, name):
    with pytest.raises(ParameterError, match=f"'{name}' parameter of ValveParams"):
        ValveParams(**kwargs)


def test_fault_spec_validation():
    with pytest.raises(ParameterError, match="kind"):
        FaultSpec("leak", 1.0)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="start_sample"):
        FaultSpec("friction", 0.1, start_sample=-1)
    assert FaultSpec("pressure_offset", -5.0).describe() == "-5 kPa input offset"


# ---------------------------------------------------------------- properties

valve_params = st.builds(
    ValveParams,
    stroke_time_s=st.floats(0.2, 10.0),
    time_constant_s=st.floats(0.05, 5.0),
    friction=st.floats(0.0, 0.3),
)
dts = st.floats(0.01, 1.0)
positions = st.floats(0.0, 1.0)
demands = st.floats(-0.5, 1.5)


@settings(max_examples=200, deadline=None)
@given(p=valve_params, dt=dts, seed=st.integers(0, 2**32 - 1), offset=st.floats(-30.0, 30.0))
def test_position_stays_within_travel(p, dt, seed, offset):
    u = band_limited_uniform(200, low=-0.3, high=1.3, min_hold=1, max_hold=20, rng=seed)
    y = simulate(u, p, dt=dt, faults=[FaultSpec("pressure_offset", offset)])
    assert np.all((y >= 0.0) & (y <= 1.0))


@settings(max_examples=100, deadline=None)
@given(ts=st.floats(0.2, 5.0), tc=st.floats(0.05, 2.0), d=st.floats(0.0, 1.0), y0=positions)
def test_without_friction_a_constant_input_settles_on_the_demand(ts, tc, d, y0):
    p = ValveParams(stroke_time_s=ts, time_constant_s=tc, friction=0.0)
    dt = 0.1
    # the stroke takes at most ts, then the first-order tail decays with tc
    n = int((ts + 40 * tc) / dt) + 2
    y = simulate(np.full(n, d), p, dt=dt, y0=y0)
    assert abs(y[-1] - d) < 1e-6


@settings(max_examples=300, deadline=None)
@given(p=valve_params, dt=dts, y=positions, e=st.floats(-1.0, 1.0))
# y + F rounds to 1.25, 2**-53 outside the band: the property, not the valve, was wrong here
@example(p=ValveParams(0.2, 0.05, 0.25), dt=1.0, y=0.9999999999999999, e=1.0)
def test_no_motion_inside_the_friction_band(p, dt, y, e):
    d = y + e * p.friction
    # the rounded sum can land just outside the band; bring it back in, in exact arithmetic
    while abs(Fraction(d) - Fraction(y)) > Fraction(p.friction):
        d = math.nextafter(d, y)
    assert step(y, d, p, dt) == y


def test_a_demand_one_rounding_error_outside_the_band_moves_the_valve():
    # the example hypothesis once found: 0.9999999999999999 + 0.25 rounds to 1.25, whose
    # distance from the position is 0.25 + 2**-53 > F, so the stem moves (here onto the stop)
    y, p = 1.0 - 2.0**-53, ValveParams(0.2, 0.05, 0.25)
    assert Fraction(1.25) - Fraction(y) - Fraction(p.friction) == Fraction(1, 2**53)
    assert step(y, y + 0.25, p, 1.0) == 1.0
    assert step(y, math.nextafter(1.25, 0.0), p, 1.0) == y  # one ulp closer: inside, no motion


@settings(max_examples=300, deadline=None)
@given(p=valve_params, dt=dts, y=positions, d=demands, extra=st.floats(0.0, 0.3))
def test_more_friction_never_moves_the_valve_further(p, dt, y, d, extra):
    stiffer = ValveParams(p.stroke_time_s, p.time_constant_s, min(p.friction + extra, 0.99))
    assert abs(step(y, d, stiffer, dt) - y) <= abs(step(y, d, p, dt) - y) + 1e-15


@settings(max_examples=300, deadline=None)
@given(p=valve_params, dt=dts, y=positions, d=demands)
def test_one_step_never_overshoots_the_demand(p, dt, y, d):
    yn = step(y, d, p, dt)
    # motion is towards the demand and stops short of it by at least the friction band
    if d >= y:
        assert y <= yn <= max(y, min(1.0, d - p.friction)) + 1e-12
    else:
        assert min(y, max(0.0, d + p.friction)) - 1e-12 <= yn <= y


@pytest.mark.parametrize("cut", [1, 137, 400, 999])
def test_blocks_with_first_sample_equal_the_whole_record(cut):
    rng = np.random.default_rng(11)
    u = band_limited_uniform(1500, rng=rng)
    faults = [
        FaultSpec("friction", 0.12, start_sample=300, ramp_samples=500),
        FaultSpec("pressure_offset", -6.0, start_sample=200, ramp_samples=900),
    ]
    whole = simulate(u, faults=faults)
    head = simulate(u[:cut], faults=faults)
    tail = simulate(u[cut - 1 :], faults=faults, y0=head[-1], first_sample=cut - 1)
    np.testing.assert_array_equal(np.concatenate([head, tail[1:]]), whole)


def test_first_sample_must_be_a_non_negative_integer():
    with pytest.raises(ParameterError, match="'first_sample'"):
        simulate(np.full(10, 0.5), first_sample=-1)
    with pytest.raises(ParameterError, match="'first_sample'"):
        simulate(np.full(10, 0.5), first_sample=1.5)
