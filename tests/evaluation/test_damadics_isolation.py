"""DAMADICS isolation end to end on a few scenarios whose signatures the physics fixes."""

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.evaluation import find_scenario, isolate_damadics, scenario_trace
from valvewatch.evaluation.damadics._isolation import isolation_decision
from valvewatch.evaluation.damadics._physical import first_stretch, healthy_sigma, rank_physical
from valvewatch.evaluation.damadics._signatures import training_scenarios

KINDS = ("f1", "f18", "f19")
TRAINING = [
    s
    for s in training_scenarios()
    if s.fault in KINDS and (s.mode == "incipient" or s.strength in (0.4, 0.8))
]
LABELS = ("f1-abrupt-0.75", "f18-abrupt-0.75", "f19-abrupt-0.5", "f14-abrupt-0.5")


@pytest.fixture(scope="module")
def result():
    calls = []
    res = isolate_damadics(
        "A3",
        seed=0,
        scenarios=[find_scenario(s) for s in LABELS],
        training=TRAINING,
        progress=lambda i, n, label: calls.append(label),
    )
    return res, calls


@pytest.mark.slow
def test_clear_signatures_are_isolated(result):
    res, calls = result
    m = res.model
    # an open bypass (flow up, X' untouched), a flow sensor reading high and a clogged
    # stem (X' short of its upper travel) are three signatures: three groups
    assert m.groups == (("f1",), ("f18",), ("f19",))
    assert m.dgn0 == ("OK", "f14") and "Ps'" in m.why_dgn0["f14"]
    rows = {r.detection.scenario.label: r for r in res.rows}
    for label in LABELS[:3]:
        r = rows[label]
        assert r.verdict == "correct" and r.isolated, label
        assert r.isolated_as == label.split("-")[0]
        assert r.isolation.r_fi == 0.0 and r.isolation.r_ti > 0.9
        assert r.isolation.t_it is not None and r.isolation.t_it <= 120
        assert r.dacc == 1.0
    # f14 changes nothing the detector sees: its diagnosis is DGN0
    f14 = rows["f14-abrupt-0.5"]
    assert f14.verdict == "DGN0" and f14.isolated_as == "DGN0" and f14.primary == "DGN0"
    assert calls[0] == "training" and calls[-1] == "done"
    assert sum(c.startswith("training fault") for c in calls) == len(TRAINING)


@pytest.mark.slow
def test_counts_confusion_and_json(result):
    res, _ = result
    c = res.counts()
    assert (c["scenarios"], c["correct"], c["in_dgn0"], c["wrong"]) == (4, 3, 1, 0)
    names, conf = res.confusion()
    assert names == ("DGN0", "f1", "f18", "f19")
    np.testing.assert_array_equal(conf, np.eye(4, dtype=int))
    d = res.to_dict()
    assert d["seed"] == 0 and len(d["scenarios"]) == 4
    row = d["scenarios"][0]
    for key in ("fault", "mode", "strength", "detected", "t_dt", "t_it", "r_fi", "r_ti",
                "r_mi", "f_si", "isolated_as", "verdict", "dacc"):  # fmt: skip
        assert key in row
    assert d["per_fault"]["f18"]["isolation_rate"] == 1.0
    assert d["signatures"]["groups"] == [["f1"], ["f18"], ["f19"]]


@pytest.fixture(scope="module")
def trace():
    return scenario_trace("f18-abrupt-0.75", seed=0)


@pytest.mark.slow
def test_decision_is_dgn0_where_dd_is_low(result, trace):
    res, _ = result
    tr = trace
    ids = isolation_decision(res.model, tr)
    assert np.all(ids[~tr.decision] == 0)
    assert np.all(ids[: res.model.window - 1] == 0)
    assert set(np.unique(ids[tr.decision]).tolist()) <= {1, 2, 3}
    with pytest.raises(ParameterError, match="memory"):
        isolation_decision(res.model, tr, memory=0)


@pytest.mark.slow
def test_physical_ranking_finds_the_fault_and_its_strength(trace):
    tr = trace
    t = tr.record.time_s
    sigma = healthy_sigma(tr.record, int(t.searchsorted(300)), int(t.searchsorted(899)), "A3")
    assert 0.001 < sigma[0] < 0.01 and 0.001 < sigma[1] < 0.02  # about the sensor noise
    a, b = first_stretch(tr)
    assert 900 <= a <= 960 and b - a == 149
    # the bypass against the other faults that raise the flow at the same position
    r = rank_physical(tr.record, a, b, ["f6", "f18", "f19"], sigma)
    assert r.kinds[0] == "f18" and abs(r.strength[0] - 0.75) <= 0.1  # grid 0.15, refined 0.05
    assert r.bic[0] < r.bic[1] - 100
