"""diagnose isolates and sizes known faults, says "unknown fault", and keeps its contract."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.diagnosis import (
    Diagnosis,
    diagnose,
    diagnose_detection,
    diagnose_record,
    hypothesis_kinds,
    identify_valve,
    merge_windows,
)
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import ValveParams, simulate

DT = 0.1
NOISE = 0.002
PAPER = ValveParams()


@pytest.fixture(scope="module")
def healthy():
    g = np.random.default_rng(0)
    u = band_limited_uniform(3000, rng=g)
    return identify_valve(u, simulate(u, PAPER, dt=DT, noise_std=NOISE, rng=g), DT, rng=0)


def faulty(seed, n=800, params=PAPER, offset_kpa=0.0, bias=0.0, gain=1.0, u=None):
    g = np.random.default_rng(seed)
    if u is None:
        u = band_limited_uniform(n + 100, rng=g)
    y = gain * simulate(u + offset_kpa / 80, params, dt=DT) + bias
    y = y + g.normal(0, NOISE, y.size)
    return u[100:], y[100:]


CASES = [
    ("friction", dict(params=replace(PAPER, friction=0.10)), 10.0, 0.5),
    ("friction", dict(params=replace(PAPER, friction=0.075)), 7.5, 0.5),
    ("pressure_offset", dict(offset_kpa=-5.0), -5.0, 0.5),
    ("stroke_time", dict(params=replace(PAPER, stroke_time_s=3.0)), 3.0, 0.3),
    ("time_constant", dict(params=replace(PAPER, time_constant_s=1.6)), 1.6, 0.16),
    ("sensor_bias", dict(bias=0.02), 2.0, 0.3),
    ("sensor_gain", dict(gain=0.95), 0.95, 0.01),
]


@pytest.mark.parametrize(("kind", "fault", "size", "tol"), CASES)
def test_each_fault_is_isolated_and_sized(healthy, kind, fault, size, tol):
    u, y = faulty(11, **fault)
    d = diagnose(u, y, DT, healthy)
    assert not d.unknown
    assert kind in d.group  # first, or indistinguishable from the first on this record
    assert "healthy" not in d.group
    h = d.hypothesis(kind)
    assert abs(h.size - size) < tol
    assert h.interval[0] <= h.size <= h.interval[1]
    assert h.unit == {"friction": "% of stroke", "pressure_offset": "kPa"}.get(kind, h.unit)


def test_friction_in_words(healthy):
    u, y = faulty(12, params=replace(PAPER, friction=0.10))
    d = diagnose(u, y, DT, healthy)
    assert d.best.fault == "friction"
    assert d.group == ("friction",)
    assert d.describe().startswith("friction rose from 5.0 % to about 10.0 % of stroke")


def test_travel_limit_tells_offset_from_sensor_bias(healthy):
    """A stem that reaches its travel limit under an offset cannot be a biased sensor."""
    g = np.random.default_rng(3)
    u = band_limited_uniform(900, rng=g, low=0.0, high=0.3)  # often near the closed end
    u, y = faulty(13, offset_kpa=-8.0, u=u)
    assert np.mean(y < 0.01) > 0.05  # the stem sits at 0 for part of the record
    d = diagnose(u, y, DT, healthy)
    assert d.best.fault == "pressure_offset"
    assert d.group == ("pressure_offset",)
    assert abs(d.best.size + 8.0) < 0.5


def test_without_travel_limits_offset_and_bias_are_one_group(healthy):
    """Away from the limits the valve is translation invariant: d - y is all it sees."""
    u = np.clip(band_limited_uniform(900, rng=4, low=0.2, high=0.8), 0, 1)
    u, y = faulty(14, offset_kpa=-2.5, u=u)
    d = diagnose(u, y, DT, healthy)
    assert set(d.group) == {"pressure_offset", "sensor_bias"}
    off, bias = d.hypothesis("pressure_offset"), d.hypothesis("sensor_bias")
    assert abs(off.probability - bias.probability) < 0.2
    assert abs(off.size / 80 * 100 - bias.size) < 0.1  # -2.5 kPa is -3.125 % of stroke
    assert "cannot tell" in d.describe()


def test_healthy_record_is_diagnosed_healthy(healthy):
    u, y = faulty(15)
    d = diagnose(u, y, DT, healthy)
    assert d.best.fault == "healthy"
    assert not d.unknown
    assert d.residual_ratio < 1.2
    assert d.best.size is None and d.best.interval is None


def test_two_faults_at_once_are_an_unknown_fault(healthy):
    u, y = faulty(16, params=replace(PAPER, friction=0.10, stroke_time_s=4.0), offset_kpa=-6)
    d = diagnose(u, y, DT, healthy)
    assert d.unknown
    assert d.residual_ratio > d.ratio_bound
    out = d.to_dict()
    assert out[0]["fault"] == "unknown"
    assert d.describe().startswith("unknown fault")


def test_contract_of_the_ranked_list(healthy):
    u, y = faulty(17, offset_kpa=5.0)
    d = diagnose(u, y, DT, healthy)
    out = json.loads(json.dumps(d.to_dict()))
    assert [h["fault"] for h in out] == [h.fault for h in d.hypotheses]
    assert sorted(h["fault"] for h in out) == sorted(hypothesis_kinds())
    for h in out:
        assert {"fault", "score", "probability", "size", "unit", "interval"} <= set(h)
    scores = [h["score"] for h in out]
    assert scores == sorted(scores)
    assert sum(h["probability"] for h in out) == pytest.approx(1.0)
    json.dumps(d.summary())
    assert d.best is d.hypotheses[0]
    assert d.best.prediction.shape == y.shape


def test_record_windows_are_merged_and_pooled(healthy):
    u, y = faulty(18, n=1600, params=replace(PAPER, friction=0.10))
    d = diagnose_record(u, y, DT, healthy, [(0, 160), (160, 320), (800, 960), (880, 1040)])
    assert d is not None
    assert d.segments == ((0, 320), (800, 1040))
    assert d.n_samples == 320 + 240
    assert d.best.fault == "friction"
    one = diagnose_record(u, y, DT, healthy, [(800, 1040)])
    alone = diagnose(u[800:1040], y[800:1040], DT, healthy)
    assert one.best.size == pytest.approx(alone.best.size)
    assert diagnose_record(u, y, DT, healthy, []) is None


def test_diagnose_detection_takes_the_faulty_windows(healthy):
    u, y = faulty(19, n=960, params=replace(PAPER, friction=0.10))
    starts = np.arange(0, 960, 160)
    result = SimpleNamespace(
        energies=SimpleNamespace(start=starts, end=starts + 160),
        faulty=np.array([False, True, True, False, True, False]),
    )
    d = diagnose_detection(u, y, DT, healthy, result)
    assert isinstance(d, Diagnosis)
    assert d.segments == ((160, 480), (640, 800))
    result.faulty[:] = False
    assert diagnose_detection(u, y, DT, healthy, result) is None
    with pytest.raises(ParameterError, match="DetectionResult"):
        diagnose_detection(u, y, DT, healthy, object())


def test_merge_windows():
    assert merge_windows([(5, 9), (0, 5), (20, 30), (25, 28)], 40) == ((0, 9), (20, 30))
    assert merge_windows([], 10) == ()
    with pytest.raises(ParameterError, match="0 <= start < stop <= 10"):
        merge_windows([(5, 11)], 10)
    with pytest.raises(ParameterError, match="integer pairs"):
        merge_windows([0.5, 1.5], 10)


def test_bad_arguments_are_refused(healthy):
    u, y = faulty(20, n=200)
    with pytest.raises(ParameterError, match="'healthy'"):
        diagnose(u, y, DT, {"friction": 0.05})
    with pytest.raises(ParameterError, match="input_range_kpa"):
        diagnose(u, y, DT, healthy, input_range_kpa=(0, 100))
    assert diagnose(u, y, DT, healthy, input_range_kpa=(20, 100)).n_samples == u.size
    with pytest.raises(ParameterError, match="at least 20 samples"):
        diagnose(u[:10], y[:10], DT, healthy)
    with pytest.raises(ParameterError, match="'alpha'"):
        diagnose(u, y, DT, healthy, alpha=0)
    with pytest.raises(ParameterError, match="'min_ratio'"):
        diagnose(u, y, DT, healthy, min_ratio=0.5)
    with pytest.raises(ParameterError, match="'fault'"):
        diagnose(u, y, DT, healthy).hypothesis("spring")


def with_onset(seed, k0, n=800, offset_kpa=0.0, bias=0.0, params=PAPER):
    """Healthy until sample k0 of the returned stretch (after 100 samples of warm-up)."""
    g = np.random.default_rng(seed)
    u = np.clip(band_limited_uniform(n + 100, rng=g, low=0.2, high=0.8), 0, 1)
    a = 100 + k0
    y = np.empty(u.size)
    y[: a + 1] = simulate(u[: a + 1], PAPER, dt=DT)
    y[a:] = simulate(u[a:] + offset_kpa / 80, params, dt=DT, y0=y[a])
    y[a:] += bias
    return u[100:], y[100:] + g.normal(0, NOISE, y.size - 100)


@pytest.mark.parametrize(("kind", "fault"), [("pressure_offset", -2.5), ("sensor_bias", 0.025)])
def test_the_onset_separates_offset_from_sensor_bias(healthy, kind, fault):
    """Away from the travel limits only the onset can tell an offset from a biased sensor."""
    args = {"offset_kpa": fault} if kind == "pressure_offset" else {"bias": fault}
    u, y = with_onset(21, 90, **args)
    throughout = diagnose(u, y, DT, healthy)
    assert {"pressure_offset", "sensor_bias"} <= set(throughout.group) or throughout.unknown
    d = diagnose(u, y, DT, healthy, onset=True)
    assert not d.unknown
    assert d.best.fault == kind
    assert d.group == (kind,)
    if kind == "sensor_bias":
        assert abs(d.best.onset - 90) <= 1  # the sensor jumps at once
        assert abs(d.best.size - 2.5) < 0.2
    else:
        assert d.best.onset <= 92  # the stem moves at the first input change after it
        assert abs(d.best.size + 2.5) < 0.3


def test_record_context_finds_the_onset_before_the_flagged_window(healthy):
    u, y = with_onset(22, 300, n=1000, params=replace(PAPER, friction=0.10))
    d = diagnose_record(u, y, DT, healthy, [(320, 480), (480, 640)], context=160)
    assert d.segments == ((160, 640),)
    assert d.best.fault == "friction"
    assert abs(d.best.size - 10.0) < 0.5
    assert 250 <= d.best.onset <= 330  # in record samples
    assert d.best.to_dict()["onset"] == d.best.onset
    with pytest.raises(ParameterError, match="'context'"):
        diagnose_record(u, y, DT, healthy, [(320, 480)], context=-1)


def test_record_context_keeps_the_unknown_fault_test(healthy):
    """With context, the run is diagnosed as diagnose(onset=True) would: same test level."""
    u, y = with_onset(22, 300, n=1000, params=replace(PAPER, friction=0.10))
    d = diagnose_record(u, y, DT, healthy, [(320, 480), (480, 640)], context=160)
    direct = diagnose(u[160:640], y[160:640], DT, healthy, onset=True)
    assert math.isfinite(d.ratio_bound) and d.ratio_bound >= 1.25
    assert d.ratio_bound == direct.ratio_bound
    assert [h.score for h in d.hypotheses] == [h.score for h in direct.hypotheses]
    assert d.best.onset == direct.best.onset + 160
    # a record no hypothesis explains is still called an unknown fault
    g = np.random.default_rng(5)
    junk = np.clip(0.5 + 0.3 * np.sin(np.arange(y.size) / 7) + g.normal(0, 0.05, y.size), 0, 1)
    d = diagnose_record(u, junk, DT, healthy, [(320, 480)], context=160)
    assert d.unknown


def test_runs_are_cut_at_gaps_and_context_stays_in_its_segment(healthy):
    u, y = faulty(23, n=1200, params=replace(PAPER, friction=0.10))
    segments = [(0, 500), (500, 1200)]  # a gap in time between samples 499 and 500
    d = diagnose_record(u, y, DT, healthy, [(320, 640)], segments=segments)
    assert d.segments == ((320, 500), (500, 640))
    d = diagnose_record(u, y, DT, healthy, [(560, 720)], segments=segments, context=160)
    assert d.segments == ((500, 720),)
    assert diagnose_record(u, y, DT, healthy, [(100, 200)], segments=[(300, 600)]) is None
    with pytest.raises(ParameterError, match="'segments'"):
        diagnose_record(u, y, DT, healthy, [(0, 160)], segments=[(0, 500), (400, 900)])
    result = SimpleNamespace(
        energies=SimpleNamespace(start=np.array([320, 480]), end=np.array([480, 640])),
        faulty=np.array([True, True]),
        segments=((0, 500), (500, 1200)),
    )
    d = diagnose_detection(u, y, DT, healthy, result)
    assert d.segments == ((320, 500), (500, 640))
