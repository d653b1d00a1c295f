"""Routine-data detection pieces: window thresholds and power, verdicts, signal problems,
the operating envelope and the excitation report. Known answers and Monte Carlo checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from valvewatch import ParameterError
from valvewatch.detection import (
    FAULTY,
    NORMAL,
    NOT_ENOUGH_EXCITATION,
    OUTSIDE_ENVELOPE,
    SIGNAL_PROBLEM,
    OperatingEnvelope,
    WindowNoise,
    excitation_report,
    find_signal_problems,
    judge_windows,
)

SIGMA = 0.002


def test_white_noise_threshold_is_the_chi_square_quantile():
    noise = WindowNoise(SIGMA**2)
    tau = noise.thresholds([160, 100], [0.0, 0.0], 0.01)
    assert tau[0] == pytest.approx(SIGMA**2 * stats.chi2.ppf(0.99, 160), rel=1e-9)
    assert tau[1] == pytest.approx(SIGMA**2 * stats.chi2.ppf(0.99, 100), rel=1e-9)


@pytest.mark.parametrize("bias", [0.005, 0.02, 0.05])
def test_threshold_with_a_bias_is_close_to_the_noncentral_chi_square(bias):
    noise = WindowNoise(SIGMA**2)
    tau = noise.thresholds([160], [bias], 0.01)[0]
    exact = SIGMA**2 * stats.ncx2.ppf(0.99, 160, bias**2 / SIGMA**2)
    assert tau == pytest.approx(exact, rel=0.01)


def test_false_alarm_rate_holds_by_monte_carlo_for_any_bias_within_the_bound():
    rng = np.random.default_rng(0)
    acf = 0.6 ** np.arange(20)  # an AR(1)-like residual
    noise = WindowNoise(SIGMA**2, acf)
    m, bound = 160, 0.01
    tau = noise.thresholds([m], [bound], 0.01)[0]
    phi = 0.6
    e = np.empty((20000, m))
    e[:, 0] = rng.normal(0, SIGMA, 20000)
    for k in range(1, m):
        e[:, k] = phi * e[:, k - 1] + rng.normal(0, SIGMA * np.sqrt(1 - phi**2), 20000)
    for d in (np.full(m, bound / np.sqrt(m)), np.r_[bound, np.zeros(m - 1)]):
        rate = np.mean(np.sum((e + d) ** 2, axis=1) > tau)
        assert rate <= 0.01 + 3 * np.sqrt(0.01 * 0.99 / 20000)


def test_power_is_a_lower_bound_by_monte_carlo():
    rng = np.random.default_rng(1)
    noise = WindowNoise(SIGMA**2)
    m, bound = 160, 0.004
    tau = noise.thresholds([m], [bound], 0.01)[0]
    s = np.zeros(m)
    s[40:70] = 0.004  # a fault's signature: a 30-sample pulse of 0.4 % of stroke
    p = noise.power(tau, s, bound)
    assert 0.05 < p < 0.99
    d = -bound * s / np.linalg.norm(s)  # the worst healthy bias: against the signature
    e = rng.normal(0, SIGMA, (20000, m))
    rate = np.mean(np.sum((e + d + s) ** 2, axis=1) > tau)
    assert rate >= p - 3 * np.sqrt(p * (1 - p) / 20000)


def _window_record(n=800):
    r = np.random.default_rng(2).normal(0, SIGMA, n)
    sig = np.zeros(n)
    sig[160:320] = 0.01  # window 1 can show the fault, the others cannot
    sig[480:640] = 0.01
    return r, {"friction": sig}


def test_verdicts_and_their_order():
    r, sigs = _window_record()
    r[480:640] += 0.01  # window 3 carries the fault
    mask = np.zeros(r.size, bool)
    mask[640:700] = True  # window 4: 60 of 160 samples masked
    u = np.full(r.size, 0.5)
    u[320:480] = 0.99  # window 2 outside the envelope
    env = OperatingEnvelope((0.2, 0.8), (0.0, 1.0))
    w = judge_windows(r, sigs, WindowNoise(SIGMA**2), mask=mask, envelope=env, u=u,
                      y=np.full(r.size, 0.5), window=160)  # fmt: skip
    assert w.verdict == (NOT_ENOUGH_EXCITATION, NORMAL, OUTSIDE_ENVELOPE, FAULTY, SIGNAL_PROBLEM)
    assert w.usable.tolist() == [160, 160, 160, 160, 100]
    s = w.summary()
    assert s["faulty"] == 1 and s["judged_fraction"] == pytest.approx(0.4)
    assert s["can_show_fraction"]["friction"] == pytest.approx(0.4)
    assert [x["verdict"] for x in w.windows()] == list(w.verdict)


def test_masked_samples_leave_the_energy():
    r, sigs = _window_record()
    r[200] = 0.5  # a spike
    mask = np.zeros(r.size, bool)
    mask[200] = True
    w = judge_windows(r, sigs, WindowNoise(SIGMA**2), mask=mask, window=160)
    assert w.verdict[1] == NORMAL and w.usable[1] == 159


def test_bad_arguments_are_named():
    r, sigs = _window_record()
    with pytest.raises(ParameterError, match="false_alarm_rate"):
        judge_windows(r, sigs, WindowNoise(SIGMA**2), false_alarm_rate=0.0)
    with pytest.raises(ParameterError, match="threshold_scale"):
        judge_windows(r, sigs, WindowNoise(SIGMA**2), threshold_scale=0.5)
    with pytest.raises(ParameterError, match="acf"):
        WindowNoise(SIGMA**2, (0.5,))


def test_spikes_are_found_exactly_and_a_fast_stroke_is_not_one():
    rng = np.random.default_rng(3)
    n = 5000
    pred = np.repeat(rng.uniform(0.1, 0.9, n // 100), 100)  # strokes between held levels
    y = pred + rng.normal(0, SIGMA, n)
    where = rng.choice(np.arange(10, n - 10), 50, replace=False)
    y[where] += rng.choice([-1, 1], 50) * rng.uniform(0.02, 0.10, 50)
    p = find_signal_problems(y, pred)
    assert set(np.flatnonzero(p.spikes)) == set(where)
    assert not p.frozen.any()


def test_frozen_stretch_is_found_and_a_stuck_noisy_valve_is_not_frozen():
    rng = np.random.default_rng(4)
    y = 0.5 + rng.normal(0, SIGMA, 4000)
    y[1000:1300] = y[1000]
    p = find_signal_problems(y, np.full(4000, 0.5))
    assert np.flatnonzero(p.frozen).tolist() == list(range(1000, 1300))
    clean = find_signal_problems(0.5 + rng.normal(0, SIGMA, 4000), np.full(4000, 0.5))
    assert not clean.frozen.any() and not clean.spikes.any()


def test_a_run_where_the_record_never_repeats_at_rest_is_frozen():
    """At rest (the prediction still) the noisy readings never repeat, so the repeat
    rate is 0: a run of 20 equal readings while the valve moves is frozen (it raised
    'math domain error' from log(0) before)."""
    rng = np.random.default_rng(5)
    pred = np.concatenate([np.full(2000, 0.5), np.linspace(0.5, 0.9, 2000)])
    y = pred + rng.normal(0, SIGMA, 4000)
    y[3000:3020] = y[3000]
    p = find_signal_problems(y, pred)
    assert p.repeat_probability == 0.0 and p.frozen_min_samples == 5
    assert np.flatnonzero(p.frozen).tolist() == list(range(3000, 3020))


@settings(max_examples=15, deadline=None)
@given(level=st.floats(0.2, 0.8), seed=st.integers(0, 2**16))
def test_quantised_noise_at_rest_is_never_frozen(level, seed):
    rng = np.random.default_rng(seed)
    q = 0.005
    y = np.round((level + rng.normal(0, SIGMA, 20000)) / q) * q
    assert not find_signal_problems(y, np.full(y.size, level)).frozen.any()


def test_readings_without_noise_get_no_frozen_stretches():
    y = np.repeat([0.3, 0.5, 0.4], 500)
    p = find_signal_problems(y, y)
    assert p.frozen_min_samples is None and not p.frozen.any()


def test_envelope_from_training_and_round_trip():
    rng = np.random.default_rng(5)
    u = rng.uniform(0.3, 0.7, 10000)
    env = OperatingEnvelope.from_training(u, u - 0.05, quantile=0.0, margin=0.05)
    assert env.input_band == pytest.approx((0.25, 0.75), abs=1e-3)
    b = np.array([[0, 100], [100, 200]])
    inside, outside = np.full(200, 0.5), np.full(200, 0.9)
    assert env.outside(np.r_[inside[:100], outside[:100]], np.full(200, 0.5), b).tolist() == [
        False,
        True,
    ]
    assert OperatingEnvelope.from_dict(env.to_dict()) == env


def test_excitation_report_counts_reversals_and_refuses_a_still_record():
    pred = np.repeat([0.3, 0.6] * 10, 50)  # 19 strokes, 18 reversals
    rep = excitation_report(pred, pred, 0.1, prediction=pred, stroke_time_s=2.0,
                            time_constant_s=1.0)  # fmt: skip
    assert rep.reversals == 18 and rep.sufficient
    assert rep.travel_strokes == pytest.approx(19 * 0.3)
    still = excitation_report(np.full(1000, 0.5), np.full(1000, 0.5), 0.1)
    assert not still.sufficient and "bump test" in still.messages[0]


def test_the_local_medians_taken_in_chunks_equal_those_taken_at_once(monkeypatch):
    """_median7 takes the 7-sample medians of a long record in chunks (np.median copies
    its windows); each is one of its row's values, so chunks change none."""
    from valvewatch.detection import _signal_problems as sp

    r = np.random.default_rng(5).normal(0.5, 0.01, 1001)
    r[::97] += 0.2
    pad = np.pad(r, 3, mode="edge")
    whole = np.median(np.lib.stride_tricks.sliding_window_view(pad, 7), axis=1)
    monkeypatch.setattr(sp, "_MEDIAN_CHUNK", 64)  # 16 chunks, the last one short
    assert np.array_equal(sp._median7(r), whole)


def test_window_norms_are_those_of_the_masked_squares_running_sum():
    """_norms fills one buffer in place (squares, mask, running sum): the numbers of
    np.where and np.cumsum on copies, bit for bit."""
    from valvewatch.detection._routine import _norms, segment_windows

    g = np.random.default_rng(8)
    sig = g.normal(0.0, 0.01, 5000)
    keep = g.random(5000) > 0.1
    b = segment_windows(5000, 160, 40)
    c = np.r_[0.0, np.cumsum(np.where(keep, sig * sig, 0.0))]
    want = np.sqrt(np.maximum(c[b[:, 1]] - c[b[:, 0]], 0.0))
    assert np.array_equal(_norms(sig, keep, b), want)
