"""The DAMADICS benchmark runner on a few scenarios whose outcome the physics fixes."""

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.evaluation import (
    STEP1_SCENARIOS,
    benchmark_damadics,
    find_scenario,
    scenario_trace,
    train_damadics_detector,
)
from valvewatch.evaluation.damadics._benchmark import dgen_record, off_delay
from valvewatch.valve.damadics import DAMADICS_FAULTS

LABELS = ("f1-abrupt-0.75", "f14-abrupt-0.75", "f18-abrupt-0.75")


@pytest.fixture(scope="module")
def result():
    calls = []
    res = benchmark_damadics(
        "A3",
        seed=0,
        scenarios=[find_scenario(s) for s in LABELS],
        progress=lambda i, n, label: calls.append((i, n, label)),
    )
    return res, calls


def test_off_delay():
    f = np.array([0, 1, 0, 0, 0, 0, 1, 0, 0], dtype=bool)
    assert off_delay(f, 0).tolist() == f.tolist()
    assert off_delay(f, 2).astype(int).tolist() == [0, 1, 1, 1, 0, 0, 1, 1, 1]
    assert off_delay(f, 10).astype(int).tolist() == [0] + [1] * 8
    g = np.random.default_rng(0).random(500) < 0.05
    for h in (1, 7, 40):
        out = off_delay(g, h)
        assert np.all(out >= g)  # never lowers the decision
        want = np.array([g[max(0, k - h) : k + 1].any() for k in range(g.size)])
        np.testing.assert_array_equal(out, want)


@pytest.mark.slow
def test_json_shape_and_progress(result):
    res, calls = result
    d = res.to_dict()
    assert d["actuator"] == "A3" and d["seed"] == 0
    assert [r["fault"] for r in d["scenarios"]] == ["f1", "f14", "f18"]
    for row in d["scenarios"]:
        assert {"fault", "mode", "strength", "t_dt", "r_fd", "r_td", "f_sd", "detected"} <= set(row)
        assert row["mode"] == "abrupt" and row["strength"] == 0.75
    assert calls[0] == (0, 3, "training") and calls[-1] == (3, 3, "done")
    assert [c[2] for c in calls[1:-1]] == list(LABELS)
    assert d["detector"]["false_alarm_rate_each"] == pytest.approx(d["false_alarm_rate"] / 2)


@pytest.mark.slow
def test_healthy_control(result):
    res, _ = result
    hc = res.to_dict()["healthy_control"]
    assert hc == res.healthy_control
    assert hc["samples"] == 1501  # as long as the longest scenario run (0..1500 s)
    assert set(hc["first_alarm_by_residual"]) == {"x", "flow"}
    assert 0.0 <= hc["fraction_high"] < 0.05
    assert hc["first_alarm_s"] is None or hc["first_alarm_s"] >= 300.0
    fewer = benchmark_damadics(
        "A3", seed=0, scenarios=[find_scenario(LABELS[0])], healthy_control=False
    )
    assert fewer.healthy_control is None and "healthy_control" not in fewer.to_dict()


@pytest.mark.slow
def test_several_processes_give_the_same_rows_bit_for_bit(result):
    res, _ = result
    calls = []
    two = benchmark_damadics(
        "A3",
        seed=0,
        scenarios=[find_scenario(s) for s in LABELS],
        workers=2,
        progress=lambda i, n, label: calls.append((i, n, label)),
    )

    def table(r):
        d = r.to_dict()
        for row in d["scenarios"]:
            row.pop("seconds", None)
        d["detector"].pop("seconds", None)
        return {k: v for k, v in d.items() if k != "seconds"}

    assert table(two) == table(res)
    assert two.healthy_control == res.healthy_control
    # training, one call as each scenario ends (in the order they end), then the end
    assert calls[0][2] == "training" and calls[-1][0] == 3
    assert sorted(c[2] for c in calls[1:-1]) == sorted(LABELS)
    with pytest.raises(ParameterError, match="'workers'"):
        benchmark_damadics("A3", workers=0)


@pytest.mark.slow
def test_what_the_physics_allows(result):
    res, _ = result
    rows = {r.scenario.label: r for r in res.rows}
    # clogging at 0.75 stops the stem at 0.25 of its stroke: the position residual sees it
    f1 = rows["f1-abrupt-0.75"]
    assert f1.indices.detected and "x" in f1.fired
    assert f1.indices.t_dt <= 30 and f1.indices.r_td >= 0.95
    # an open bypass adds flow at the same position: only the flow residual sees it
    f18 = rows["f18-abrupt-0.75"]
    assert f18.indices.detected and f18.fired == ("flow",)
    assert f18.indices.t_dt <= 30 and f18.indices.r_td >= 0.95
    # the chamber-pressure sensor's fault changes only Ps', which DGen does not output
    f14 = rows["f14-abrupt-0.75"]
    assert not f14.indices.detected and f14.fired == ()
    assert all(r.indices.r_fd == 0.0 for r in res.rows)


@pytest.mark.slow
def test_scenario_trace_repeats_the_benchmarks_row(result):
    res, _ = result
    tr = scenario_trace("f18-abrupt-0.75", seed=0)
    row = next(r for r in res.rows if r.scenario.label == "f18-abrupt-0.75")
    assert tr.indices == row.indices
    assert tr.record.time_s[-1] == 1500.0 and tr.decision.shape == tr.record.time_s.shape
    assert np.all(tr.decision[tr.fired["flow"]])


@pytest.mark.slow
def test_false_alarms_on_fresh_healthy_data():
    det = train_damadics_detector("A3", rng=5, hold=0)
    rec = dgen_record(3600, rng=np.random.default_rng(77))
    _, score, fired, dd = det.decide(rec)
    assert np.isnan(score["x"][: det.window - 1]).all() and not dd[: det.window - 1].any()
    # nominal 2e-4 of the windows; overlapping windows fire in runs, so allow a margin
    assert dd.mean() <= 0.01
    assert set(fired) == {"x", "flow"}


@pytest.mark.slow
def test_healthy_residual_levels():
    det = train_damadics_detector("A3", rng=1)
    rms = det.summary["residual_rms"]
    assert 0.7 < rms["flow"] < 1.3  # the flow residual in units of its healthy spread
    # the recurrent predictor from CV and the measured pressures follows the stem's answer
    # to DGen's pressure swings (from CV alone and the linear term: about 0.016)
    assert rms["x"] < 0.006
    assert rms["x"] <= 1.02 * rms["x_without_pressure_term"]  # the linear term does no harm


def test_bad_arguments():
    with pytest.raises(ParameterError, match="actuator"):
        benchmark_damadics("A4")
    with pytest.raises(ParameterError, match="false_alarm_rate"):
        benchmark_damadics("A3", false_alarm_rate=0.7)
    with pytest.raises(ParameterError, match="window"):
        benchmark_damadics("A3", window=1)
    with pytest.raises(ParameterError, match="seed"):
        benchmark_damadics("A3", seed=-1)
    with pytest.raises(ParameterError, match="scenarios"):
        benchmark_damadics("A3", scenarios=[])
    faults = DAMADICS_FAULTS.values()  # one scenario per abrupt size and per ramp
    assert len(STEP1_SCENARIOS) == sum(
        len(d.benchmark_abrupt) + (d.benchmark_ramp_s is not None) for d in faults
    )


def test_pressure_features_lag_by_one_sample():
    from valvewatch.evaluation.damadics._benchmark import pressure_features

    p1, p2 = np.array([1.0, 2.0, 3.0]), np.array([5.0, 6.0, 7.0])
    f = pressure_features(p1, p2)
    assert f.tolist() == [[1, 1, 5, 1, 5], [1, 2, 6, 1, 5], [1, 3, 7, 2, 6]]


@pytest.fixture(scope="module")
def a1_result():
    labels = ("f16-abrupt-0.75", "f19-abrupt-0.75")
    return benchmark_damadics("A1", seed=0, scenarios=[find_scenario(s) for s in labels])


@pytest.mark.slow
def test_a1_runs_on_its_own_test_signals(a1_result):
    # DGen's A3 pressures used to put A1's 1 MPa transducers at the top of their range, and
    # A1 was refused; with its own operating point it trains and runs
    d = a1_result.to_dict()
    assert d["actuator"] == "A1" and d["seed"] == 0
    assert [(r["fault"], r["mode"], r["strength"]) for r in d["scenarios"]] == [
        ("f16", "abrupt", 0.75),
        ("f19", "abrupt", 0.75),
    ]
    for row in d["scenarios"]:
        assert row["t_fd"] == 0.0 and row["t_hor"] == 1500.0
        assert 0.0 <= row["r_fd"] <= 1.0 and 0.0 <= row["r_td"] <= 1.0
        assert isinstance(row["detected"], bool)
        if row["detected"]:
            assert 0.0 <= row["t_dt"] <= 600.0 and row["f_sd"] == pytest.approx(0.75)
    rms = d["detector"]["residual_rms"]
    assert 0.7 < rms["flow"] < 1.3  # the flow law fits A1's healthy flow to its noise
    # the flow sensor's fault (F' read 1.75 times) is seen by the flow residual alone
    f19 = next(r for r in a1_result.rows if r.scenario.fault == "f19")
    assert f19.indices.detected and "flow" in f19.fired


@pytest.mark.slow
def test_a2_trains_on_its_own_test_signals():
    det = train_damadics_detector("A2", rng=3)
    assert det.actuator == "A2"
    assert 0.7 < det.summary["residual_rms"]["flow"] < 1.3
    rec = dgen_record(900, actuator="A2", rng=np.random.default_rng(4))
    _, _, _, dd = det.decide(rec)
    assert dd.mean() <= 0.05  # healthy: at most a short false firing held for 120 s
