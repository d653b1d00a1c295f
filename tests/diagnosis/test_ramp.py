"""Ramping faults: diagnosed as a ramp of the right kind with the right size now and rate;
a constant fault stays constant; the ramp's forward model reduces to the constant one."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from valvewatch.diagnosis import (
    default_valves,
    diagnose,
    diagnose_record,
    diagnosis_trials,
    hypothesis_kind,
    identify_valve,
    predict_segments,
    ramp_cases,
)
from valvewatch.diagnosis._forward import Segment
from valvewatch.diagnosis._ramp import RampFit, predict_ramp, ramp_kinds, ramp_rate
from valvewatch.diagnosis._ramp_trials import ramp_record
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

DT = 0.1
NOISE = 0.002
PAPER = ValveParams()
N, WARM = 800, 100
HOURS = (N + WARM) * DT / 3600  # the ramps below grow over the whole record


@pytest.fixture(scope="module")
def healthy():
    g = np.random.default_rng(0)
    u = band_limited_uniform(3000, rng=g)
    return identify_valve(u, simulate(u, PAPER, dt=DT, noise_std=NOISE, rng=g), DT, rng=0)


def ramped(seed, fault):
    """A record whose fault ramps from 0 at its first sample to full size at its last."""
    g = np.random.default_rng(seed)
    u = band_limited_uniform(N + WARM, rng=g)
    y = simulate(u, PAPER, dt=DT, faults=[fault], noise_std=NOISE, rng=g)
    return u[WARM:], y[WARM:]


RAMPS = [
    # kind, fault, size now, rate per hour, size tolerance
    ("friction", FaultSpec("friction", 0.10, 0, N + WARM), 10.0, 5.0 / HOURS, 0.2),
    ("pressure_offset", FaultSpec("pressure_offset", 5.0, 0, N + WARM), 5.0, 5.0 / HOURS, 0.2),
    ("pressure_offset", FaultSpec("pressure_offset", -5.0, 0, N + WARM), -5.0, -5 / HOURS, 0.2),
]


@pytest.mark.parametrize("onset", [False, True])
@pytest.mark.parametrize(("kind", "fault", "size", "rate", "tol"), RAMPS)
def test_a_ramp_is_diagnosed_as_that_kind_ramping(healthy, kind, fault, size, rate, tol, onset):
    u, y = ramped(21, fault)
    d = diagnose(u, y, DT, healthy, onset=onset)
    assert not d.unknown  # a well-explained ramp passes the "unknown fault" test
    assert kind in d.group and "healthy" not in d.group
    h = d.hypothesis(kind)
    assert h.mode == "ramp"
    assert abs(h.size - size) < tol
    assert h.interval[0] <= h.size <= h.interval[1]
    assert abs(h.rate - rate) < 0.1 * abs(rate)
    assert h.rate_interval[0] <= h.rate <= h.rate_interval[1]
    assert h.rate_unit == f"{h.unit}/h"


def test_the_same_faults_without_ramps_are_unknown(healthy):
    """What the ramps are for: the constant hypotheses leave the residual unexplained."""
    u, y = ramped(21, RAMPS[0][1])
    d = diagnose(u, y, DT, healthy, ramps=False)
    assert d.unknown
    assert all(h.mode == "constant" and h.rate is None for h in d.hypotheses)


def test_a_stroke_time_ramp_from_the_trials_is_sized(healthy):
    case = next(c for c in ramp_cases(PAPER, N + WARM, DT) if c.kind == "stroke_time")
    g = np.random.default_rng(5)
    u, y = ramp_record(case, PAPER, NOISE, N, WARM, DT, g)
    d = diagnose(u, y, DT, healthy, onset=True)
    assert not d.unknown and d.best.fault == "stroke_time" and d.best.mode == "ramp"
    assert d.best.size == pytest.approx(3.0, abs=0.1)
    assert d.best.rate == pytest.approx(case.rate, rel=0.15)  # 40 s/h


CONSTANT = [
    ("friction", dict(params=replace(PAPER, friction=0.10))),
    ("pressure_offset", dict(offset_kpa=-5.0)),
    ("stroke_time", dict(params=replace(PAPER, stroke_time_s=3.0))),
    ("sensor_bias", dict(bias=0.02)),
]


@pytest.mark.parametrize("seed", [31, 32])
@pytest.mark.parametrize(("kind", "fault"), CONSTANT)
def test_a_constant_fault_stays_constant(healthy, kind, fault, seed):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(N + WARM, rng=g)
    p = fault.get("params", PAPER)
    y = simulate(u + fault.get("offset_kpa", 0.0) / 80, p, dt=DT) + fault.get("bias", 0.0)
    y = y + g.normal(0, NOISE, y.size)
    d = diagnose(u[WARM:], y[WARM:], DT, healthy)
    assert not d.unknown and kind in d.group
    assert d.hypothesis(kind).mode == "constant"
    assert d.hypothesis(kind).rate is None


def test_a_step_inside_the_stretch_stays_a_step(healthy):
    """With onsets fitted, a step is a constant fault at its onset, not a ramp."""
    g = np.random.default_rng(41)
    u = band_limited_uniform(N + WARM, rng=g)
    y = simulate(u, PAPER, dt=DT, faults=[FaultSpec("friction", 0.10, WARM + 300)])
    y = y + g.normal(0, NOISE, y.size)
    d = diagnose(u[WARM:], y[WARM:], DT, healthy, onset=True)
    assert d.best.fault == "friction" and d.best.mode == "constant"
    assert abs(d.best.onset - 300) <= 5


def test_a_ramp_runs_on_across_the_gaps_between_runs(healthy):
    """Windows flagged apart: the ramp is linear in the record's time, gaps included."""
    u, y = ramped(22, FaultSpec("friction", 0.10, 0, N + WARM))
    windows = [(100, 260), (420, 580), (740, 800)]
    d = diagnose_record(u, y, DT, healthy, windows)
    h = d.hypothesis("friction")
    assert not d.unknown and d.best.fault == "friction" and h.mode == "ramp"
    assert h.size == pytest.approx(10.0, abs=0.3)
    assert h.rate == pytest.approx(5.0 / HOURS, rel=0.15)


@pytest.mark.parametrize("kind", ramp_kinds())
def test_a_ramp_without_change_is_the_constant_model(healthy, kind):
    """The ramp's forward model with equal ends reproduces the constant hypothesis's."""
    g = np.random.default_rng(7)
    seg = Segment(band_limited_uniform(300, rng=g), simulate(band_limited_uniform(300, rng=g)))
    k = hypothesis_kind(kind)
    x = float(k.grid(healthy)[len(k.grid(healthy)) // 3])
    const = predict_segments([seg], [k.candidate(healthy, x)], DT)[0][0]
    ramp = predict_ramp(k, healthy, [seg], [0], np.array([x]), np.array([x]), DT)[0][0]
    np.testing.assert_allclose(ramp, const, atol=1e-9)


def test_to_dict_carries_mode_and_rate(healthy):
    u, y = ramped(21, RAMPS[0][1])
    d = diagnose(u, y, DT, healthy)
    out = json.loads(json.dumps(d.to_dict()))
    top = out[0]
    assert top["fault"] == "friction" and top["mode"] == "ramp"
    assert top["rate_unit"] == "% of stroke/h" and top["rate"] > 0
    lo, hi = top["rate_interval"]
    assert lo <= top["rate"] <= hi
    assert {"fault", "score", "probability", "size", "unit", "interval", "baseline"} <= set(top)
    assert d.describe().startswith("friction rising, now about 10.0 % of stroke (+")
    assert "%/h)" in d.describe()
    u, y = ramped(21, FaultSpec("friction", 0.10, 0, 0))
    y = y + 0.05 * np.sin(np.arange(y.size) / 3)  # nothing explains this
    d = diagnose(u, y, DT, healthy)
    assert d.unknown
    first = d.to_dict()[0]
    assert first["fault"] == "unknown" and first["mode"] is None and first["rate"] is None


def test_ramp_trials_report_mode_size_and_rate():
    res = diagnosis_trials(default_valves()[:1], trials=1, ramp=True, onset=True, rng=4)
    rows = {r["case"]: r for r in res.table("paper")}
    assert list(rows) == [c.label for c in ramp_cases(PAPER, N + WARM, DT)]
    for r in rows.values():
        assert r["trials"] == 1 and r["ramp_chosen"] == 1.0, r
        assert r["isolated_in_group"] == 1.0, r
        assert r["rate_error"]["median"] is not None
    fr = rows["friction 5 -> 10 % ramp"]
    assert fr["error"]["p90"] < 1.0  # % of stroke
    assert fr["rate_error"]["p90"] < 0.1 * 5.0 / HOURS
    assert res.settings["ramp"] is True
    assert not math.isnan(res.headline("paper")["isolated"])


def test_an_undetermined_ramp_has_no_rate_interval(healthy):
    """A singular Jacobian gives an infinite covariance: no interval."""
    k = hypothesis_kind("friction")
    fit = RampFit(0.05, 0.10, np.zeros(10), np.diag([math.inf, math.inf]), 900)
    rate, interval = ramp_rate(k, healthy, fit, DT)
    assert rate == pytest.approx(5.0 / HOURS) and interval is None
    fit = RampFit(0.05, 0.10, np.zeros(10), np.diag([1e-8, 1e-8]), 900)
    rate, interval = ramp_rate(k, healthy, fit, DT)
    half = 1.959963984540054 * math.sqrt(2e-8) * 100 / HOURS
    assert interval == pytest.approx((rate - half, rate + half))
