"""The Table 1 protocol and the small-fault experiment, with a first-principles predictor.

The predictor here is the simulator with a slightly wrong friction (4.5 % instead of 5 %),
so the residual holds model error as well as noise; the trained neural predictor is used by
the CLI tests and the benchmark.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.evaluation import (
    PAPER_FAULTS,
    PaperSetup,
    PhysicalPredictor,
    fault_label,
    fig3_data,
    fig5_data,
    simulate_trials,
    small_faults,
    table1,
    wilson_interval,
)
from valvewatch.valve import FaultSpec, ValveParams

MODEL = PhysicalPredictor(ValveParams(friction=0.045))


def test_table1_protocol_and_json_shape():
    res = table1(MODEL, trials=200, calibration_windows=2000, seed=3)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["seed"] == 3
    assert [r["fault"] for r in d["rows"]] == [
        "friction 5 % -> 10 %",
        "-5 kPa input offset",
        "-8 kPa input offset",
    ]
    for row in d["rows"]:
        assert row["trials"] == 200
        assert 0.97 <= row["success_rate"] <= 1.0
        assert 0.97 <= row["one_class_success_rate"] <= 1.0
        k = round(row["success_rate"] * 200)
        assert row["success_rate_interval"] == pytest.approx(list(wilson_interval(k, 200)))
    assert [r["paper_success_rate"] for r in d["rows"]] == [1.0, 0.99, 1.0]
    assert d["one_class_rule"]["rule"] == "one-class"
    assert d["one_class_rule"]["calibration_windows"] == 2000
    assert d["setup"]["noise_std"] == 0.002
    assert set(d["roc_auc_one_class"]) == {r["fault"] for r in d["rows"]}


@pytest.mark.slow
def test_table1_is_reproducible_from_its_seed():
    a = table1(MODEL, trials=20, train_trials=40, calibration_windows=1000, seed=7)
    b = table1(MODEL, trials=20, train_trials=40, calibration_windows=1000, seed=7)
    assert [r.to_dict() for r in a.rows] == [r.to_dict() for r in b.rows]
    assert a.one_class == b.one_class


def test_table1_refuses_odd_trials():
    with pytest.raises(ParameterError, match="even integer"):
        table1(MODEL, trials=15)


def test_trials_are_balanced_and_faulty_ones_differ():
    ts = simulate_trials(3, 2, PAPER_FAULTS[1], rng=0)
    assert ts.u.shape == (5, 160) and ts.faulty.tolist() == [False] * 3 + [True] * 2
    assert np.all((ts.u >= 0) & (ts.u < 1))
    with pytest.raises(ParameterError, match="'fault'"):
        simulate_trials(1, 1, None)


def test_small_faults_and_false_alarm_check():
    res = small_faults(MODEL, trials=300, calibration_windows=2000, healthy_windows=2000, seed=1)
    d = json.loads(json.dumps(res.to_dict()))
    rates = {r["fault"]: r["detection_rate"] for r in d["rows"]}
    assert rates["-2 kPa input offset"] >= 0.95
    assert rates["-2 kPa input offset"] >= rates["-1 kPa input offset"]
    far = d["false_alarm_check"]
    assert far["healthy_windows"] == 2000
    assert far["false_alarm_rate"] == far["false_alarms"] / 2000
    lo, hi = far["false_alarm_rate_interval"]
    assert [lo, hi] == pytest.approx(list(wilson_interval(far["false_alarms"], 2000)))
    assert lo <= 0.01  # consistent with the chosen rate


def test_figure_data():
    f3 = fig3_data(MODEL, signals=60, seed=2)
    assert len(f3.normal) == len(f3.faulty) == 30
    assert f3.faulty.residual.min() > f3.normal.residual.max()
    f5 = fig5_data(PhysicalPredictor(), samples=300, seed=0)
    assert f5.y.shape == f5.prediction.shape == (300,)
    assert f5.nrmse < 0.05 and f5.fit_percent > 95


def test_fault_labels():
    assert fault_label(FaultSpec("friction", 0.06)) == "friction 5 % -> 6 %"
    assert fault_label(FaultSpec("pressure_offset", -2.0)) == "-2 kPa input offset"


def test_a_trial_simulates_its_warmup_and_its_window() -> None:
    assert PaperSetup().trial_samples == 210
    assert PaperSetup(warmup=0, window=100).trial_samples == 100
