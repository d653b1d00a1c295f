"""The physical model's detector on closed-loop records, and the travel-stop windows."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch import ModelFileError, ParameterError
from valvewatch.closedloop import Historian, LoadDisturbance, paper_valve, simulate_loop
from valvewatch.detection import FAULTY, SIGNAL_PROBLEM
from valvewatch.diagnosis import (
    FaultTarget,
    PhysicalDetector,
    diagnose_record,
    identify_valve,
    travel_stop_windows,
)
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

LOAD = LoadDisturbance(walk_std=0.1)
NOISY = Historian(position_noise_std=0.002)


def _loop(seed, valve=None, minutes=30.0, historian=NOISY):
    return simulate_loop(60.0 * minutes, valve=valve, load=LOAD, historian=historian, rng=seed)


@pytest.fixture(scope="module")
def detector():
    tr = _loop(1)
    return PhysicalDetector.train(tr.u, tr.y, tr.dt)


@pytest.mark.slow
def test_training_identifies_the_valve_and_its_noise(detector):
    fit = detector.fit
    assert fit.friction == pytest.approx(0.05, abs=0.001)
    assert detector.noise.variance**0.5 == pytest.approx(0.002, rel=0.1)
    assert detector.threshold_scale == pytest.approx(1.0, abs=0.1)
    assert detector.input_advance == 0


def test_fresh_healthy_records_raise_few_false_alarms(detector):
    faulty = windows = 0
    for seed, friction in ((10, 0.045), (11, 0.05), (12, 0.055)):
        rec = _loop(seed, paper_valve(ValveParams(friction=friction)), minutes=20.0)
        s = detector.judge(rec.u, rec.y, rec.dt).summary()
        faulty, windows = faulty + s["faulty"], windows + s["windows"]
        assert s["judged_fraction"] >= 0.8
    assert windows == 3 * 75 and faulty <= 4  # 1 % of 225 is 2.25; 4 or more has p < 0.2


@pytest.mark.parametrize(
    ("valve", "kind"),
    [
        (paper_valve(faults=[FaultSpec("friction", 0.07)]), "friction"),
        (paper_valve(faults=[FaultSpec("pressure_offset", -3.0)]), "pressure_offset"),
        (paper_valve(ValveParams(time_constant_s=2.0)), "time_constant"),
    ],
)
def test_faults_are_found_where_the_window_can_show_them(detector, valve, kind):
    rec = _loop(2, valve)
    w = detector.judge(rec.u, rec.y, rec.dt).windows
    can = w.can_show[kind] & w.judged
    assert can.sum() >= 5
    assert w.faulty[can].mean() >= 0.9


def test_a_record_that_cannot_show_anything_is_not_judged(detector):
    still = np.full(2000, 0.5)
    rec_y = simulate(still, noise_std=0.002, rng=3)
    w = detector.judge(still, rec_y, 0.1).windows
    assert not w.judged.any() and not w.faulty.any()


def test_spikes_and_freezes_are_signal_problems_not_faults(detector):
    h = Historian(position_noise_std=0.002, spike_fraction=0.01, frozen_per_hour=4, frozen_s=30.0)
    rec = _loop(4, minutes=30.0, historian=h)
    j = detector.judge(rec.u, rec.y, rec.dt)
    assert set(np.flatnonzero(j.problems.spikes)) <= set(np.flatnonzero(rec.spikes))
    assert j.problems.spikes.sum() >= 0.9 * rec.spikes.sum()
    assert j.problems.frozen.sum() >= 0.9 * rec.frozen.sum()
    verdicts = j.windows.verdict
    assert SIGNAL_PROBLEM in verdicts and verdicts.count(FAULTY) <= 2


def _same_windows(got, want):
    assert got.verdict == want.verdict
    assert np.array_equal(got.bounds, want.bounds)
    for a, b in ((got.energy, want.energy), (got.threshold, want.threshold)):
        assert np.array_equal(a, b, equal_nan=True)  # NaN: a window without usable samples
    assert np.array_equal(got.usable, want.usable)
    for k in want.power:
        assert np.array_equal(got.power[k], want.power[k])
        assert np.array_equal(got.can_show[k], want.can_show[k])


@pytest.fixture(scope="module")
def troubled():
    """A friction fault with spikes and frozen stretches, 10 minutes."""
    h = Historian(position_noise_std=0.002, spike_fraction=0.01, frozen_per_hour=4, frozen_s=30.0)
    return _loop(7, paper_valve(faults=[FaultSpec("friction", 0.07)]), minutes=10.0, historian=h)


def test_a_window_is_judged_from_the_samples_up_to_its_end_only(detector, troubled):
    """Causal: the record cut after a window gives that window and those before it the
    same verdicts and numbers, to the bit, as the whole record (the live monitor sees
    only the samples up to a window's end when it judges it)."""
    rec = troubled
    whole = detector.judge(rec.u, rec.y, rec.dt, step=40).windows
    assert len(set(whole.verdict)) >= 2
    for cut in (160, 1000, 2999, 4000):
        part = detector.judge(rec.u[:cut], rec.y[:cut], rec.dt, step=40).windows
        n = len(part.verdict)
        assert n == int(np.sum(whole.bounds[:, 1] <= cut)) and n >= 1
        keep = slice(0, n)
        _same_windows(part, whole.__class__(
            whole.bounds[keep], whole.energy[keep], whole.threshold[keep], whole.usable[keep],
            whole.verdict[:n], {k: v[keep] for k, v in whole.power.items()},
            {k: v[keep] for k, v in whole.can_show.items()}, whole.false_alarm_rate,
            whole.min_power,
        ))  # fmt: skip


def test_a_segment_fed_in_chunks_is_judged_as_the_whole_record(detector, troubled):
    """The SegmentJudge, fed the samples in irregular chunks and asked for each window as
    soon as it is complete (the monitor's way), gives the record's judgement."""
    from valvewatch.diagnosis import SegmentJudge
    from valvewatch.diagnosis._segment_judge import WindowTable

    rec = troubled
    u, y = np.asarray(rec.u, dtype=np.float64), np.asarray(rec.y, dtype=np.float64)
    whole = detector.judge(u, y, rec.dt)
    sj = SegmentJudge(detector)
    rng = np.random.default_rng(0)
    parts, k, w = [], 0, detector.window
    while k < u.size:
        m = int(rng.integers(1, 400))
        sj.add(u[k : k + m], y[k : k + m])
        k = min(k + m, u.size)
        while (len(parts) + 1) * w <= k:
            s = len(parts) * w
            parts.append((0, sj.judge(s, s + w)))
    table = WindowTable(len(parts))
    for a, j in parts:
        table.put(a, j)
    _same_windows(table.windows(), whole.windows)
    assert sj._u.size <= 4 * w + 400  # the context, not the record, is kept


@pytest.mark.parametrize("block", [161, 1000])
def test_the_record_s_block_and_lookahead_change_no_number(detector, troubled, monkeypatch,
                                                           block):  # fmt: skip
    """A record is given to its judge, and simulated, a block at a time; any block gives
    the windows, the prediction and the signal problems of one window at a time."""
    from valvewatch.diagnosis import _physical_detector

    rec = troubled
    u, y = np.asarray(rec.u, dtype=np.float64), np.asarray(rec.y, dtype=np.float64)
    whole = detector.judge(u, y, rec.dt)
    monkeypatch.setattr(_physical_detector, "_BLOCK", block)
    again = detector.judge(u, y, rec.dt)
    _same_windows(again.windows, whole.windows)
    np.testing.assert_array_equal(again.prediction, whole.prediction)
    np.testing.assert_array_equal(again.problems.mask, whole.problems.mask)
    monkeypatch.setattr(_physical_detector, "_BLOCK", 0)
    one = detector.judge(u, y, rec.dt)
    _same_windows(one.windows, whole.windows)
    np.testing.assert_array_equal(one.prediction, whole.prediction)


def test_round_trip_gives_the_same_verdicts(detector):
    again = PhysicalDetector.from_dict(json.loads(json.dumps(detector.to_dict())))
    rec = _loop(5, paper_valve(faults=[FaultSpec("friction", 0.07)]), minutes=10.0)
    a = detector.judge(rec.u, rec.y, rec.dt).windows
    b = again.judge(rec.u, rec.y, rec.dt).windows
    assert a.verdict == b.verdict and np.allclose(a.threshold, b.threshold, rtol=1e-12)


def test_refusals(detector):
    rec = _loop(6, minutes=5.0)
    with pytest.raises(ParameterError, match="sample time"):
        detector.judge(rec.u, rec.y, 1.0)
    with pytest.raises(ParameterError, match="distinct names"):
        two = (FaultTarget("friction", 0.02), FaultTarget("friction", 0.05))
        PhysicalDetector(detector.fit, detector.noise, detector.envelope, targets=two)
    with pytest.raises(ParameterError, match="kind"):
        FaultTarget("spring", 0.1)
    with pytest.raises(ModelFileError, match="physical_detector"):
        PhysicalDetector.from_dict({"kind": "model"})


@pytest.mark.parametrize(
    ("faults", "fault"),
    [
        ([FaultSpec("sensor_bias", 0.02)], "sensor_bias"),
        ([FaultSpec("sensor_bias", -0.03)], "sensor_bias"),
        ([FaultSpec("pressure_offset", 1.6)], "pressure_offset"),
    ],
)
def test_a_record_that_reaches_a_stop_tells_a_bias_from_an_offset(faults, fault):
    # inputs beyond the range (12..108 kPa) drive the stem into both stops
    u = band_limited_uniform(3000, low=-0.1, high=1.1, rng=1)
    fit = identify_valve(u, simulate(u, noise_std=0.002, rng=2), 0.1, rng=0)
    u2 = band_limited_uniform(1600, low=-0.1, high=1.1, rng=5)
    y = simulate(u2, faults=faults, noise_std=0.002, rng=6)
    pred = simulate(u2 + fit.offset, fit.params)
    at_stop = (pred <= 0) | (pred >= 1)
    off_stops = [(a, a + 160) for a in range(0, 1600, 160) if not at_stop[a : a + 160].any()][:3]
    stops = travel_stop_windows(u2, y, 0.1, fit)
    assert stops and all(b - a == 160 for a, b in stops)
    alone = diagnose_record(u2, y, 0.1, fit, off_stops, context=160)
    assert alone.best.probability < 0.9  # offset and bias are one model off the stops
    both = diagnose_record(u2, y, 0.1, fit, off_stops + stops, context=160)
    assert both.best.fault == fault and both.best.probability > 0.9


def test_no_stop_windows_where_the_stem_never_reaches_a_stop():
    u = band_limited_uniform(2000, low=0.1, high=0.9, rng=3)
    fit = identify_valve(u, simulate(u, noise_std=0.002, rng=4), 0.1, rng=0)
    assert travel_stop_windows(u, simulate(u, rng=5), 0.1, fit) == []


@pytest.mark.parametrize(
    ("valve", "fault"),
    [
        (paper_valve(faults=[FaultSpec("friction", 0.10)]), "friction"),
        (paper_valve(ValveParams(time_constant_s=2.0)), "time_constant"),
    ],
)
def test_the_detector_diagnoses_its_flagged_windows(detector, valve, fault):
    rec = _loop(7, valve, minutes=20.0)
    j = detector.judge(rec.u, rec.y, rec.dt)
    d = detector.diagnose(rec.u, rec.y, rec.dt, j)
    assert d is not None and d.best.fault == fault


def test_no_diagnosis_without_a_faulty_window(detector):
    still = np.full(2000, 0.5)
    y = simulate(still, noise_std=0.002, rng=3)
    j = detector.judge(still, y, 0.1)
    assert not j.windows.faulty.any()
    assert detector.diagnose(still, y, 0.1, j) is None


def test_predict_segments_equals_the_batch_simulated_and_mapped_on_copies(monkeypatch):
    """predict_segments finds each row's first move in chunks and maps the stem through
    gain and bias in place: the numbers of the mask and the copies it replaced."""
    from valvewatch.diagnosis import _forward as fw

    u = band_limited_uniform(3000, rng=9)
    u[:400] = 0.5  # a start at rest: the start position is re-estimated
    y = simulate(u, noise_std=0.002, rng=10, y0=0.5)
    p = ValveParams()
    cands = [fw.Candidate(p), fw.Candidate(ValveParams(friction=0.2), 0.01, 0.002, 1.01),
             fw.Candidate(p, -0.02, -0.001, 0.99)]  # fmt: skip
    monkeypatch.setattr(fw, "_MOVE_CHUNK", 64)
    got = fw.predict_segments([fw.Segment(u, y)], cands, 0.1)[0]
    params = [c.params for c in cands]
    off = np.array([c.offset for c in cands])[:, None]
    bias = np.array([c.bias for c in cands])
    gain = np.array([c.gain for c in cands])
    y0 = np.clip((y[0] - bias) / gain, 0.0, 1.0)
    ub = np.broadcast_to(u, (3, u.size)) + off
    yt = simulate(ub, params, dt=0.1, y0=y0)
    moved = yt != yt[:, :1]
    k = np.where(moved.any(axis=1), np.argmax(moved, axis=1), u.size)
    assert (k > 64).any()  # the chunks matter
    rest = k > 1
    y0 = np.where(rest, np.clip((np.cumsum(y)[k - 1] / k - bias) / gain, 0.0, 1.0), y0)
    want = gain[:, None] * simulate(ub, params, dt=0.1, y0=y0) + bias[:, None]
    assert np.array_equal(got, want)
