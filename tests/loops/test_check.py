"""check_loop end to end: simulated loops with known stiction, cannot-tell cases, the JSON."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.data import LoopRecord
from valvewatch.loops import (
    CANNOT_TELL,
    NO_STICTION,
    STICTION,
    SimulatedCase,
    Thresholds,
    check_loop,
    check_loops,
    simulated_case,
    simulated_cases,
    stiction_actuator,
)


@pytest.fixture(scope="module")
def sticky_flow():
    return simulated_case(SimulatedCase("flow", "stiction", 4.0, 2.0, "choudhury", 11))


@pytest.mark.parametrize(
    ("loop_type", "model", "s", "j"),
    [
        ("flow", "choudhury", 4.0, 2.0),
        ("flow", "he", 3.0, 1.0),
        ("pressure", "choudhury", 6.0, 3.0),
    ],
)
def test_a_sticking_valve_in_a_simulated_loop_is_found_and_sized(loop_type, model, s, j):
    check = check_loop(simulated_case(SimulatedCase(loop_type, "stiction", s, j, model, 5)))
    assert check.verdict.verdict == STICTION and check.verdict.probability > 0.8
    assert check.size_pct == pytest.approx(s, abs=1.0)
    lo, hi = check.interval_pct
    assert lo <= check.size_pct <= hi
    assert check.oscillation.present


@pytest.mark.parametrize("kind", ["aggressive", "outside"])
@pytest.mark.parametrize("loop_type", ["flow", "pressure"])
def test_a_healthy_valve_under_aggressive_tuning_or_an_outside_oscillation_is_not_stiction(
    kind, loop_type
):
    check = check_loop(simulated_case(SimulatedCase(loop_type, kind, 0.0, 0.0, "choudhury", 3)))
    assert check.verdict.verdict == NO_STICTION
    assert check.size_pct is None and check.interval_pct is None


def test_the_json_has_the_contracts_fields(sticky_flow):
    d = json.loads(json.dumps(check_loop(sticky_flow).to_dict()))
    assert set(d["oscillation"]) >= {"present", "period_s", "regularity"}
    st = d["stiction"]
    assert st["verdict"] in ("stiction", "no stiction", "cannot tell")
    assert set(st) >= {"probability", "size_pct", "slip_jump_pct", "interval_pct", "methods"}
    assert {m["name"] for m in st["methods"]} == {"horch", "he_curve_fit", "bicoherence",
                                                   "hammerstein"}  # fmt: skip
    assert all(set(m) >= {"name", "verdict", "statistic"} for m in st["methods"])
    assert set(d["valve"]) >= {"travel_pct", "reversals", "time_at_limits_s"}
    assert d["samples"] == sticky_flow.n_samples and d["dt_s"] == sticky_flow.dt


def _record(op, pv, **kw):
    return LoopRecord(op=np.asarray(op, float), pv=np.asarray(pv, float), dt=10.0, **kw)


def test_a_dead_pv_a_short_record_and_a_loop_that_never_moves_cannot_tell():
    g = np.random.default_rng(0)
    op = 40 + np.cumsum(g.normal(0, 0.1, 600))
    dead = check_loop(_record(op, np.full(600, 3.5e-44)))
    assert dead.verdict.verdict == CANNOT_TELL and "PV does not move" in dead.verdict.reason
    short = check_loop(_record(op[:60], g.normal(size=60)))
    assert short.verdict.verdict == CANNOT_TELL and "too short" in short.verdict.reason
    still = check_loop(_record(40 + 0.01 * g.normal(size=600), g.normal(size=600)))
    assert still.verdict.verdict == CANNOT_TELL and "no oscillation" in still.verdict.reason
    assert still.verdict.probability == 0.5 and still.size_pct is None


def test_manual_stretches_are_left_out(sticky_flow):
    auto = np.ones(sticky_flow.n_samples, bool)
    auto[300:1400] = False  # the longest stretch in automatic is the last 100 samples
    rec = _record(sticky_flow.op, sticky_flow.pv, sp=sticky_flow.sp, auto=auto)
    check = check_loop(rec)
    assert (check.signals.start, check.signals.stop) == (0, 300)
    assert check.health.time_in_manual_s == pytest.approx(1100 * 10.0)
    never = check_loop(_record(sticky_flow.op, sticky_flow.pv, auto=np.zeros(auto.size, bool)))
    assert never.verdict.verdict == CANNOT_TELL and never.signals is None


def test_loops_with_one_outside_oscillation_share_it():
    g = np.random.default_rng(4)
    k = np.arange(1500)
    common = np.sin(2 * np.pi * k / 40.0)

    def noise():
        return 0.1 * g.normal(size=k.size)

    recs = [
        _record(50 - 3 * common + noise(), 10 + common + noise(), tag="A"),
        _record(50 + 2 * np.roll(common, 5) + noise(), 20 + np.roll(common, 9) + noise(), tag="B"),
        _record(50 + np.cumsum(g.normal(0, 0.05, k.size)), g.normal(size=k.size), tag="C"),
    ]
    checks = check_loops(recs)
    assert [c.oscillation_source for c in checks] == ["shared", "shared", "unknown"]
    assert checks[0].shared_with == ("B",) and checks[1].shared_with == ("A",)
    assert check_loop(recs[0]).oscillation_source == "unknown"


def test_the_thresholds_are_checked():
    with pytest.raises(ParameterError, match="'explained'"):
        Thresholds(explained=0.0)
    with pytest.raises(ParameterError, match="'stiction_r2'"):
        Thresholds(stiction_r2=1.5)


def test_the_simulated_cases_are_reproducible_and_cover_the_issue():
    a, b = simulated_cases(2, rng=7), simulated_cases(2, rng=7)
    assert a == b
    assert {c.loop_type for c in a} == {"flow", "pressure", "level", "temperature"}
    sticky = [c for c in a if c.stiction]
    assert all(1.0 <= c.size_pct <= 10.0 and 0.0 <= c.slip_jump_pct <= c.size_pct for c in sticky)
    r1, r2 = simulated_case(a[0]), simulated_case(a[0])
    np.testing.assert_array_equal(r1.op, r2.op)
    with pytest.raises(ParameterError, match="'model'"):
        stiction_actuator(1.0, 0.5, model="karnopp")


def test_the_share_of_a_stick_slip_cycle_a_record_keeps():
    from valvewatch.loops._verdict import harmonic_share

    # a self-regulating loop's PV keeps its harmonics; a level's rate of change, the mean
    # over a sample interval, keeps less of them the fewer samples a period has
    assert harmonic_share(8.0, False) == 1.0 and harmonic_share(None, True) == 1.0
    shares = [harmonic_share(p, True) for p in (4.0, 8.0, 15.0, 50.0, 1e6)]
    assert all(a < b for a, b in itertools.pairwise(shares))
    assert shares[0] < 0.1 and 0.3 < shares[1] < 0.5 and shares[-1] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize(("s", "j", "seed"), [(4.8, 3.0, 7), (7.6, 5.4, 8)])
def test_a_level_whose_valve_cycles_in_a_few_samples_is_found(s, j, seed):
    check = check_loop(simulated_case(SimulatedCase("level", "stiction", s, j, "choudhury", seed)))
    period = check.oscillation.period_s / check.record.dt
    assert check.oscillation.present and period < 12
    assert check.verdict.verdict == STICTION
    # the OP moves over 1 % of span a sample there: the band is not known finer than
    # that, and the interval, widened by the OP's step at the slips, holds the true S
    lo, hi = check.interval_pct
    assert check.fit.slip_step_pct > 1.0
    assert lo <= s <= hi and lo <= check.size_pct <= hi
