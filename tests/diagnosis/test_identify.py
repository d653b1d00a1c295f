"""identify_valve recovers known valves; its intervals cover; PhysicalFit round-trips."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch._errors import ModelFileError
from valvewatch.diagnosis import (
    Candidate,
    PhysicalFit,
    Segment,
    identify_valve,
    predict_segments,
)
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

DT = 0.1


def record(params: ValveParams, noise: float, seed: int, n: int = 3000, offset_kpa=0.0):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    faults = [FaultSpec("pressure_offset", offset_kpa)] if offset_kpa else []
    y = simulate(u, params, dt=DT, faults=faults, noise_std=noise, rng=g)
    return u, y


VALVES = [
    (ValveParams(), 0.002, 0.0),
    (ValveParams(1.0, 0.3, 0.01), 0.001, 0.0),
    (ValveParams(6.0, 3.0, 0.15), 0.005, 0.0),
    (ValveParams(4.0, 0.5, 0.08), 0.003, 3.0),
    (ValveParams(3.0, 1.5, 0.03), 0.002, -4.0),
]


@pytest.mark.parametrize(("params", "noise", "offset_kpa"), VALVES)
def test_recovers_known_valves(params, noise, offset_kpa):
    u, y = record(params, noise, seed=7, offset_kpa=offset_kpa)
    fit = identify_valve(u, y, DT, rng=0)
    assert abs(fit.friction - params.friction) < 0.005
    assert abs(fit.stroke_time_s / params.stroke_time_s - 1) < 0.1
    assert abs(fit.time_constant_s / params.time_constant_s - 1) < 0.1
    assert abs(fit.offset_kpa - offset_kpa) < 0.5
    assert fit.n_samples == 3000
    assert 0.8 * noise < fit.residual_rms < 1.2 * noise
    assert fit.friction_interval[0] <= fit.friction <= fit.friction_interval[1]
    assert fit.params == ValveParams(fit.stroke_time_s, fit.time_constant_s, fit.friction)


def test_intervals_cover_the_truth_over_seeds():
    truth = ValveParams()
    hits = {"friction": 0, "stroke_time": 0, "time_constant": 0, "offset": 0}
    seeds = range(20)
    for s in seeds:
        u, y = record(truth, 0.002, seed=100 + s)
        fit = identify_valve(u, y, DT, rng=s)
        hits["friction"] += fit.friction_interval[0] <= 0.05 <= fit.friction_interval[1]
        hits["stroke_time"] += fit.stroke_time_interval_s[0] <= 2 <= fit.stroke_time_interval_s[1]
        hits["time_constant"] += (
            fit.time_constant_interval_s[0] <= 1 <= fit.time_constant_interval_s[1]
        )
        hits["offset"] += fit.offset_interval[0] <= 0 <= fit.offset_interval[1]
    # nominal 95 %: loosely, at least 14 of 20 (P(X < 14) ~ 1e-5 at 95 %) and not all
    # intervals absurdly wide (checked by the recovery test's tolerances)
    for name, k in hits.items():
        assert k >= 14, (name, k)


def test_same_rng_same_fit():
    u, y = record(ValveParams(), 0.002, seed=3)
    a = identify_valve(u, y, DT, rng=5)
    b = identify_valve(u, y, DT, rng=5)
    assert a == b


def test_a_stuck_start_is_estimated_from_the_rest_samples():
    """The start of a segment at rest is the mean of the measured samples at rest."""
    p = ValveParams(friction=0.3)
    u = np.r_[np.full(100, 0.5), np.full(100, 0.95)]
    y = simulate(u, p, dt=DT, y0=0.55)
    noisy = y.copy()
    noisy[0] += 0.02  # one bad sample
    noisy[1:100] += np.tile([0.001, -0.001], 50)[:99]
    pred = predict_segments([Segment(u, noisy)], [Candidate(p)], DT)[0][0]
    assert abs(pred[0] - 0.55) < 0.001
    np.testing.assert_allclose(pred[:100], pred[0])
    assert pred[-1] > 0.6  # then it moved


def test_forward_model_offset_equals_the_simulators_fault():
    g = np.random.default_rng(1)
    u = band_limited_uniform(500, rng=g)
    p = ValveParams(friction=0.0)  # no rest at the start: y0 stays the first sample
    y_ref = simulate(u, p, dt=DT, faults=[FaultSpec("pressure_offset", -6.0)], y0=0.4)
    pred = predict_segments(
        [Segment(u, y_ref)], [Candidate(p, offset=-6.0 / p.input_span_kpa)], DT
    )[0][0]
    np.testing.assert_allclose(pred, y_ref, atol=1e-12)
    # bias and gain act on the measured position only
    meas = 1.1 * y_ref + 0.03
    pred2 = predict_segments(
        [Segment(u, meas)], [Candidate(p, offset=-6.0 / 80, bias=0.03, gain=1.1)], DT
    )[0][0]
    np.testing.assert_allclose(pred2, meas, atol=1e-12)


def test_round_trip_through_json():
    u, y = record(ValveParams(), 0.002, seed=2, n=1000)
    fit = identify_valve(u, y, DT, rng=0)
    back = PhysicalFit.from_dict(json.loads(json.dumps(fit.to_dict())))
    assert back == fit
    assert "friction 5.0" in fit.describe() or "friction 4.9" in fit.describe()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("friction"), "lacks the field"),
        (lambda d: d.update(extra=1), "unknown field"),
        (lambda d: d.update(version=99), "version 99"),
        (lambda d: d.update(kind="model"), "kind 'physical_fit'"),
        (lambda d: d.update(friction_se=-1.0), "friction_se"),
        (lambda d: d.update(friction=1.5), "friction"),
        (lambda d: d.update(stroke_time_interval_s=[3.0, 1.0]), "stroke_time_interval_s"),
        (lambda d: d.update(residual_rms=0.0), "residual_rms"),
        (lambda d: d.update(n_samples=2.5), "n_samples"),
        (lambda d: d.update(dt="0.1"), "dt"),
    ],
)
def test_from_dict_refuses_bad_fits(change, message):
    u, y = record(ValveParams(), 0.002, seed=2, n=400)
    d = identify_valve(u, y, DT, rng=0).to_dict()
    change(d)
    with pytest.raises(ModelFileError, match=message):
        PhysicalFit.from_dict(d)


def test_bad_input_is_refused_with_the_argument_named():
    u, y = record(ValveParams(), 0.002, seed=2, n=400)
    with pytest.raises(ParameterError, match="at least 200 samples"):
        identify_valve(u[:100], y[:100], DT)
    with pytest.raises(ParameterError, match="'dt'"):
        identify_valve(u, y, 0.0)
    with pytest.raises(ParameterError, match="one length"):
        identify_valve(u, y[:-1], DT)
    bad = y.copy()
    bad[17] = math.nan
    with pytest.raises(ParameterError, match=r"'y'.*sample 17"):
        identify_valve(u, bad, DT)
    with pytest.raises(ParameterError, match="input_range_kpa"):
        identify_valve(u, y, DT, input_range_kpa=(100, 20))


def test_offset_units_follow_the_input_range():
    u, y = record(ValveParams(input_low_kpa=0, input_high_kpa=200), 0.002, seed=4, n=2000)
    fit = identify_valve(u, y, DT, input_range_kpa=(0, 200), rng=0)
    assert fit.input_span_kpa == 200
    assert fit.offset_kpa == pytest.approx(200 * fit.offset)
    lo, hi = fit.offset_interval_kpa
    assert hi == pytest.approx(200 * fit.offset_interval[1])
    assert lo == pytest.approx(200 * fit.offset_interval[0])
    shifted = replace(fit, offset=0.01)
    assert shifted.offset_kpa == pytest.approx(2.0)


def test_segments_are_simulated_apart():
    """Two recordings joined end to end: with their segments the fit sees no jump."""
    p = ValveParams(3.0, 0.8, 0.07)
    u1, y1 = record(p, 0.002, seed=11, n=1500)
    g = np.random.default_rng(12)
    u2 = band_limited_uniform(1500, rng=g)
    y2 = simulate(u2, p, dt=DT, y0=1.0 - y1[-1], noise_std=0.002, rng=g)
    u, y = np.r_[u1, u2], np.r_[y1, y2]
    fit = identify_valve(u, y, DT, segments=[(0, 1500), (1500, 3000)], rng=0)
    assert fit.n_samples == 3000
    assert abs(fit.friction - p.friction) < 0.005
    assert fit.residual_rms < 1.2 * 0.002
    short = identify_valve(u, y, DT, segments=[(0, 1500), (1500, 1510)], rng=0)
    assert short.n_samples == 1500  # a stretch under 20 samples is left out
    with pytest.raises(ParameterError, match="segments"):
        identify_valve(u, y, DT, segments=[(0, 1600), (1500, 3000)])
    with pytest.raises(ParameterError, match="at least 200"):
        identify_valve(u, y, DT, segments=[(0, 100), (200, 250)])


def test_a_stroke_time_the_record_cannot_show_gets_no_narrow_interval():
    """With Tc / Ts > 1 the velocity limit is never reached: Ts is not determined."""
    p = ValveParams(1.5, 1.8, 0.05)
    u, y = record(p, 0.002, seed=21)
    fit = identify_valve(u, y, DT, rng=0)
    lo, hi = fit.stroke_time_interval_s
    assert lo < 0.1 * p.stroke_time_s and hi > 10 * p.stroke_time_s
    assert "not determined" in fit.describe()
    assert abs(fit.friction - p.friction) < 0.005  # the rest is still identified
    assert abs(fit.time_constant_s / p.time_constant_s - 1) < 0.1
    assert fit.friction_interval[1] - fit.friction_interval[0] < 0.005
    PhysicalFit.from_dict(json.loads(json.dumps(fit.to_dict())))  # still a valid fit
    assert "not determined" not in identify_valve(*record(ValveParams(), 0.002, 3), DT).describe()


def test_the_grid_simulated_in_chunks_gives_the_same_fit(monkeypatch: pytest.MonkeyPatch) -> None:
    from valvewatch.diagnosis import _identify

    u, y = record(ValveParams(), 0.002, 7, n=1500)
    segments = [(0, 700), (700, 1500)]
    sizes: list[int] = []
    real = _identify.predict_segments

    def spy(seg, cands, dt):  # type: ignore[no-untyped-def]
        sizes.append(len(cands))
        return real(seg, cands, dt)

    monkeypatch.setattr(_identify, "predict_segments", spy)
    chunked = identify_valve(u, y, DT, segments=segments, rng=0)
    assert max(sizes) == _identify.GRID_CHUNK  # the 195 grid starts, 8 at a time
    monkeypatch.setattr(_identify, "GRID_CHUNK", 1000)
    whole = identify_valve(u, y, DT, segments=segments, rng=0)
    assert max(sizes) == 195  # the whole grid in one call
    assert whole == chunked  # every estimate and interval, bit for bit
