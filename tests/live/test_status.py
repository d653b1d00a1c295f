"""NE 107 status: the mapping, its precedence and the evidence measured on a window."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.live import (
    NE107,
    PRECEDENCE,
    AlarmState,
    TrainingEnvelope,
    WindowEvidence,
    device_status,
    training_envelope,
    window_evidence,
)

ENV = TrainingEnvelope(input_low=0.1, input_high=0.9, max_stop_s=2.0, friction=0.05)
MOVING = WindowEvidence(0.2, 0.8, 0, 0.0)


def status(state=AlarmState.NORMAL, active=False, evidence=MOVING, problem=None):
    return device_status(
        alarm_state=state,
        alarm_active=active,
        evidence=evidence,
        envelope=ENV,
        signal_problem=problem,
    )


def test_codes_are_the_opc_ua_di_device_health_enumeration():
    assert [(s.name, int(s)) for s in NE107] == [
        ("NORMAL", 0),
        ("FAILURE", 1),
        ("CHECK_FUNCTION", 2),
        ("OFF_SPEC", 3),
        ("MAINTENANCE_REQUIRED", 4),
    ]
    assert NE107.NORMAL.label == "Good" and NE107.OFF_SPEC.label == "Out of specification"
    assert PRECEDENCE[0] is NE107.FAILURE and PRECEDENCE[-1] is NE107.NORMAL


def test_each_condition_alone():
    assert status().status is NE107.NORMAL and status().reasons == ()
    r = status(AlarmState.UNACKNOWLEDGED, True)
    assert r.status is NE107.MAINTENANCE_REQUIRED and "unacknowledged" in r.reasons[0]
    assert status(AlarmState.ACKNOWLEDGED, True).status is NE107.MAINTENANCE_REQUIRED
    # the condition cleared: the latched alarm waits for a reset, the valve is good
    assert status(AlarmState.LATCHED, False).status is NE107.NORMAL
    assert status(AlarmState.SHELVED, True).status is NE107.CHECK_FUNCTION
    assert status(AlarmState.SUPPRESSED).reasons == ("alarm out of service",)
    still = WindowEvidence(0.50, 0.53, 0, 0.0)  # moved 3 % < 5 % friction band
    r = status(evidence=still)
    assert r.status is NE107.CHECK_FUNCTION and "no movement" in r.reasons[0]
    assert status(evidence=WindowEvidence(0.0, 0.8, 7, 0.0)).status is NE107.OFF_SPEC
    r = status(evidence=WindowEvidence(0.2, 0.8, 0, 3.0))
    assert r.status is NE107.OFF_SPEC and "travel stop" in r.reasons[0]
    assert status(evidence=WindowEvidence(0.2, 0.8, 0, 2.0)).status is NE107.NORMAL
    for p in ("bad", "stale", "missing"):
        r = status(problem=p, evidence=None)
        assert r.status is NE107.FAILURE and r.reasons == (f"signals {p}",)
    assert status(evidence=None).status is NE107.CHECK_FUNCTION


def test_precedence_and_all_reasons_kept():
    r = status(AlarmState.UNACKNOWLEDGED, True, WindowEvidence(0.0, 0.8, 3, 0.0))
    assert r.status is NE107.OFF_SPEC
    assert len(r.reasons) == 2 and "outside the trained range" in r.reasons[0]
    r = status(AlarmState.UNACKNOWLEDGED, True, WindowEvidence(0.0, 0.8, 3, 0.0), "stale")
    assert r.status is NE107.FAILURE and len(r.reasons) == 3
    assert r.to_dict()["code"] == 1 and r.to_dict()["status"] == "failure"


@given(
    state=st.sampled_from(list(AlarmState)),
    active=st.booleans(),
    problem=st.sampled_from([None, "bad", "stale", "missing"]),
    lo=st.floats(0, 1),
    span=st.floats(0, 1),
    outside=st.integers(0, 3),
    stop=st.floats(0, 5),
)
def test_status_is_the_most_severe_condition(state, active, problem, lo, span, outside, stop):
    ev = WindowEvidence(lo, lo + span, outside, stop)
    r = status(state, active, ev, problem)
    assert isinstance(r.status, NE107)
    assert (r.status is NE107.NORMAL) == (r.reasons == ())
    assert (r.status is NE107.FAILURE) == (problem is not None)
    if problem is None and state in (AlarmState.SHELVED, AlarmState.SUPPRESSED):
        assert r.status is NE107.CHECK_FUNCTION


def test_window_evidence_and_training_envelope():
    dt = 0.1
    u = np.r_[np.linspace(0.1, 0.9, 80), np.full(20, 0.95)]
    y = np.r_[np.linspace(0.1, 0.9, 80), np.full(20, 1.0)]
    env = training_envelope(u, y, dt)
    assert env.input_low == pytest.approx(0.1) and env.input_high == pytest.approx(0.95)
    assert env.max_stop_s == pytest.approx(2.0)
    w = window_evidence(np.r_[u, 0.0], np.r_[y, 1.0], dt, ENV)
    assert w.outside_range == 21  # 20 at 0.95 > 0.91 and the 0.0 < 0.09
    assert w.stop_s == pytest.approx(2.1)
    assert w.input_change == pytest.approx(0.95)
    with pytest.raises(ParameterError, match="'u' and 'y'"):
        window_evidence([0.1, 0.2], [0.1], dt, ENV)
    with pytest.raises(ParameterError, match="'input_high'"):
        TrainingEnvelope(input_low=0.5, input_high=0.5)
    with pytest.raises(ParameterError, match="'signal_problem'"):
        status(problem="late")


@pytest.mark.parametrize(
    ("verdict", "status"),
    [
        ("not enough excitation", NE107.CHECK_FUNCTION),
        ("signal problem", NE107.CHECK_FUNCTION),
        ("outside the trained envelope", NE107.OFF_SPEC),
    ],
)
def test_a_window_that_cannot_tell_is_never_failure(verdict, status):
    """A routine-data verdict that could not judge its window says so in the status
    (never Failure: the device has not failed), and outranks a confirmed alarm."""
    ev = WindowEvidence(0.2, 0.8, 0, 0.0, not_judged=verdict)
    r = device_status(alarm_state=AlarmState.UNACKNOWLEDGED, alarm_active=True, evidence=ev,
                      envelope=TrainingEnvelope())  # fmt: skip
    assert r.status is status
    assert r.reasons[0] == f"cannot tell: {verdict} in the last window (not judged)"
    judged = device_status(alarm_state=AlarmState.NORMAL, alarm_active=False,
                           evidence=WindowEvidence(0.2, 0.8, 0, 0.0),
                           envelope=TrainingEnvelope())  # fmt: skip
    assert judged.status is NE107.NORMAL
