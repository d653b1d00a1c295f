"""diagnosis_trials: the tables add up, and the paper's valve is isolated and sized."""

from __future__ import annotations

import json

import pytest

from valvewatch import ParameterError
from valvewatch.diagnosis import TrialValve, default_valves, diagnosis_trials, issue_cases
from valvewatch.valve import ValveParams


def test_issue_cases_of_the_paper_valve():
    cases = {c.label: c for c in issue_cases(ValveParams())}
    assert [c.label for c in cases.values() if c.issue] == [
        "friction 5 -> 10 %",
        "friction 5 -> 7.5 %",
        "offset -8 kPa",
        "offset -5 kPa",
        "offset -2.5 kPa",
        "offset +5 kPa",
        "stroke time 2 -> 3 s",
        "sensor bias +2 %",
    ]
    assert cases["friction 5 -> 10 %"].params.friction == pytest.approx(0.10)
    assert cases["stroke time 2 -> 3 s"].params.stroke_time_s == pytest.approx(3.0)
    assert cases["sensor bias +2 %"].size == 2.0 and cases["sensor bias +2 %"].bias == 0.02
    assert cases["no fault"].kind == "healthy"


@pytest.fixture(scope="module")
def trials():
    return diagnosis_trials(default_valves()[:1], trials=2, segment=400, train=2000, rng=3)


@pytest.mark.slow
def test_tables_add_up(trials):
    n_cases = len(issue_cases(ValveParams()))
    assert len(trials.rows) == 2 * n_cases
    conf = trials.confusion("paper")
    assert sum(sum(v.values()) for v in conf.values()) == len(trials.rows)
    assert all(sum(v.values()) == 2 for v in conf.values())
    table = trials.table("paper")
    assert len(table) == n_cases
    head = trials.headline("paper")
    assert head["faulty_trials"] == 2 * 8
    out = json.loads(json.dumps(trials.to_dict()))
    assert out["settings"]["seed"] == 3
    assert set(out["valves"]) == {"paper"}
    ident = out["valves"]["paper"]["identification"]
    assert ident["fits"] == 2
    assert ident["friction"]["p90"] < 0.5  # % of stroke


def test_paper_valve_is_isolated_and_sized(trials):
    rows = {r["case"]: r for r in trials.table("paper")}
    for r in rows.values():
        if r["kind"] == "healthy":
            continue
        assert r["isolated_in_group"] == 1.0, r
    for label in ("friction 5 -> 10 %", "friction 5 -> 7.5 %", "stroke time 2 -> 3 s"):
        assert rows[label]["isolated"] == 1.0
    assert rows["friction 5 -> 10 %"]["error"]["p90"] < 1.0  # % of stroke
    for label in ("offset -8 kPa", "offset -5 kPa", "offset -2.5 kPa", "offset +5 kPa"):
        assert rows[label]["error"]["p90"] < 1.0  # kPa


def test_bad_arguments():
    with pytest.raises(ParameterError, match="'trials'"):
        diagnosis_trials(trials=0)
    with pytest.raises(ParameterError, match="'segment'"):
        diagnosis_trials(trials=1, segment=5)
    with pytest.raises(ParameterError, match="'warmup'"):
        diagnosis_trials(trials=1, warmup=-1)
    v = TrialValve("x", ValveParams(), 0.002)
    t = diagnosis_trials([v], trials=1, segment=100, train=400, rng=0)
    with pytest.raises(ParameterError, match="'valve'"):
        t.identification("paper")


@pytest.mark.slow
def test_trials_with_onsets_isolate_offset_and_bias_apart():
    t = diagnosis_trials(default_valves()[:1], trials=2, segment=600, train=2000, onset=True, rng=4)
    rows = {r["case"]: r for r in t.table("paper")}
    assert t.settings["onset"] is True
    for label in ("offset -2.5 kPa", "sensor bias +2 %"):
        assert rows[label]["isolated"] == 1.0, rows[label]
    assert rows["sensor bias +2 %"]["onset_error"]["p90"] <= 2
    assert t.headline("paper")["isolated"] >= 15 / 16
    assert all(r.onset_true is None for r in t.rows if r.kind == "healthy")


def test_trials_without_onsets_report_no_onset(trials):
    assert all(r.onset_estimate is None and r.onset_true is None for r in trials.rows)


def test_trials_report_a_line_per_valve_and_an_indented_line_per_trial() -> None:
    from valvewatch.diagnosis._trials import default_valves, diagnosis_trials

    lines: list[str] = []
    valves = default_valves()[:2]
    diagnosis_trials(valves, trials=2, segment=160, train=600, rng=0, progress=lines.append)
    steps = [ln for ln in lines if not ln.startswith(" ")]
    assert steps == [
        f"valve {j} of 2 ({v.name}): 2 x 11 faulty records" for j, v in enumerate(valves, 1)
    ]
    trials = [ln.split(" done")[0] for ln in lines if ln.startswith("  ")]
    assert trials == ["  trial 1 of 2", "  trial 2 of 2"] * 2
