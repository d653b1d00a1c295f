"""PID, CID and FFID from a hand-made isolation decision, and the indices that follow."""

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.evaluation.damadics._indices import (
    TimeZones,
    diagnosis_accuracy,
    isolation_indices,
    isolation_signals,
)

T = np.arange(1600.0)
Z = TimeZones(300.0, 900.0, 1500.0)
RAMP = np.clip((T - 900.0) / 600.0, 0.0, 1.0)


def decision(*spans: tuple[float, float, int]) -> np.ndarray:
    """DGN0 everywhere but the given spans, each pointing at one diagnosis."""
    d = np.zeros(T.size, dtype=np.int64)
    for a, b, g in spans:
        d[(T >= a) & (T < b)] = g
    return d


def test_a_false_isolation_then_a_wrong_group_then_the_right_one():
    # four diagnoses: DGN0, DGN1 (the fault's), DGN2, DGN3
    d = decision((400, 460, 1), (920, 1000, 2), (1000, 1600, 1))
    pid, cid, ffid = isolation_signals(d, 1, 4)
    assert pid.sum() == 60 + 600 and cid.sum() == 80
    assert np.all(ffid == (d == 0))
    r = isolation_indices(pid, T, Z, RAMP, cid)
    assert r.t_it == 100.0  # from t_from to the last leading edge of PID, 1000 s
    assert r.r_fi == pytest.approx(60 / 600)
    assert r.r_ti == pytest.approx(500 / 600)
    assert r.f_si == pytest.approx(100 / 600)
    assert r.r_mi == pytest.approx(80 / 1200)


def test_a_set_decision_counts_every_other_diagnosis_in_cid():
    flags = np.zeros((T.size, 4), dtype=bool)
    flags[:, 0] = T < 950
    flags[T >= 950, 1] = True
    flags[T >= 950, 3] = True  # the decision {DGN1, DGN3} after 950 s
    pid, cid, ffid = isolation_signals(flags, 1)
    assert pid.sum() == 650 and ffid.sum() == 950
    assert set(cid.tolist()) == {0, 1} and cid.sum() == 650
    r = isolation_indices(pid, T, Z, None, cid)
    assert r.t_it == 50.0 and r.r_fi == 0.0


def test_a_fault_of_dgn0_has_pid_equal_to_ffid():
    d = decision((1000, 1600, 2))
    pid, cid, ffid = isolation_signals(d, 0, 3)
    np.testing.assert_array_equal(pid, ffid)
    assert cid.sum() == 600  # DGN2 is the only complementary diagnosis pointed at
    r = isolation_indices(pid, T, Z, None, cid)
    assert r.r_fi == 1.0  # DGN0 holds the fault, so fault-free time counts as isolation


def test_bad_decisions_are_refused():
    with pytest.raises(ParameterError, match="points at diagnosis 3"):
        isolation_signals([0, 3], 1, 3)
    with pytest.raises(ParameterError, match="primary"):
        isolation_signals([0, 1], 5, 3)
    with pytest.raises(ParameterError, match="1-D of ints"):
        isolation_signals(np.zeros((3, 2)), 0)
    with pytest.raises(ParameterError, match="elementary diagnosis"):
        isolation_signals(np.array([0.5, 1.0]), 0)


def test_diagnosis_accuracy():
    acc, mean = diagnosis_accuracy([2, 1, 5])  # DGN0 = {OK, f14}, {f18}, a group of five
    np.testing.assert_allclose(acc, [0.5, 1.0, 0.2])
    assert mean == pytest.approx(1.7 / 3)
    with pytest.raises(ParameterError):
        diagnosis_accuracy([0, 1])
