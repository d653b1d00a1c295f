"""The ISA-18.2 alarm state machine: known sequences and properties over random events."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.live import (
    Acknowledge,
    AlarmConfig,
    AlarmState,
    AlarmStatus,
    RemoveFromService,
    ReturnToService,
    Shelve,
    Tick,
    Unshelve,
    Window,
    flood_count,
    initial_status,
    step,
)

S = AlarmState


def run(events, config=None, status=None):
    s = initial_status() if status is None else status
    trans = []
    for ev in events:
        s, tr = step(s, ev, config)
        trans += tr
    return s, trans


def windows(pattern, t0=0.0, dt=16.0):
    """'FFN' -> faulty, faulty, normal windows ending dt apart."""
    return [Window(t0 + dt * (i + 1), c == "F") for i, c in enumerate(pattern)]


# --- known answers -------------------------------------------------------------------------


def test_on_delay_two_of_three():
    s, tr = run(windows("FNN"))
    assert s.state is S.NORMAL and tr == []
    s, tr = run(windows("FNF"))
    assert s.state is S.UNACKNOWLEDGED
    assert [(t.time, t.from_state, t.to_state, t.event) for t in tr] == [
        (48.0, S.NORMAL, S.UNACKNOWLEDGED, "window")
    ]
    assert "2 of the last 3" in tr[0].cause
    assert s.raised_at == 48.0
    s, _ = run(windows("FNNF"))  # the first fault fell out of the last three
    assert s.state is S.NORMAL


def test_on_delay_is_configurable():
    cfg = AlarmConfig(on_count=3, on_window=5)
    assert run(windows("FFNN"), cfg)[0].state is S.NORMAL
    assert run(windows("FNFNF"), cfg)[0].state is S.UNACKNOWLEDGED


def test_full_latching_cycle():
    ev = windows("FF")  # raised at 32
    ev += [Acknowledge(40.0, by="op")]
    ev += windows("NNN", t0=40.0)  # clears at 88 after 3 normal windows
    ev += [Acknowledge(100.0)]
    s, tr = run(ev)
    assert [(t.from_state, t.to_state) for t in tr] == [
        (S.NORMAL, S.UNACKNOWLEDGED),
        (S.UNACKNOWLEDGED, S.ACKNOWLEDGED),
        (S.ACKNOWLEDGED, S.LATCHED),
        (S.LATCHED, S.NORMAL),
    ]
    assert [t.time for t in tr] == [32.0, 40.0, 88.0, 100.0]
    assert tr[1].by == "op"
    assert s.state is S.NORMAL and not s.latched and s.raised_at is None


def test_non_latching_clears_after_acknowledgement():
    cfg = AlarmConfig(latching=False)
    s, tr = run([*windows("FF"), Acknowledge(40.0), *windows("NNN", t0=40.0)], cfg)
    assert s.state is S.NORMAL
    assert tr[-1].from_state is S.ACKNOWLEDGED and "off-delay" in tr[-1].cause


def test_return_to_normal_unacknowledged_then_ack():
    _, tr = run([*windows("FFNNN"), Acknowledge(200.0)])
    assert [t.to_state for t in tr] == [S.UNACKNOWLEDGED, S.RTN_UNACKNOWLEDGED, S.NORMAL]


def test_off_delay_needs_consecutive_normal_windows():
    s, _ = run(windows("FFNNFNN"))
    assert s.state is S.UNACKNOWLEDGED and s.active
    s, _ = run(windows("FFNNFNNN"))
    assert s.state is S.RTN_UNACKNOWLEDGED and not s.active


def test_reactivation_from_rtn_raises_again():
    s, tr = run(windows("FFNNNFF"))
    assert [t.to_state for t in tr] == [S.UNACKNOWLEDGED, S.RTN_UNACKNOWLEDGED, S.UNACKNOWLEDGED]
    assert s.raised_at == 16.0 * 7


def test_shelving_hides_and_expires_to_active_state():
    ev = [Shelve(0.0, 100.0, by="op"), *windows("FFF")]  # condition active at 32, hidden
    s, tr = run(ev)
    assert s.state is S.SHELVED and s.active and s.shelved_until == 100.0
    assert [t.to_state for t in tr] == [S.SHELVED]
    assert "shelved for" in tr[0].cause
    s, tr2 = step(s, Tick(100.0))
    assert s.state is S.UNACKNOWLEDGED and tr2[0].event == "shelve_expired"
    assert s.raised_at == 100.0  # annunciated when the shelf expired


def test_shelf_expiry_back_to_normal_or_rtn():
    # shelved while normal, fault comes and goes while shelved: normal on expiry
    s, _ = run([Shelve(0.0, 500.0), *windows("FFNNN")])
    s, tr = step(s, Tick(600.0))
    assert s.state is S.NORMAL and tr[0].from_state is S.SHELVED
    # shelved while unacknowledged, condition clears while shelved: rtn_unacknowledged
    s, _ = run([*windows("FF"), Shelve(40.0, 500.0), *windows("NNN", t0=40.0)])
    s, tr = step(s, Window(700.0, False))
    assert s.state is S.RTN_UNACKNOWLEDGED and s.raised_at == 32.0


def test_unshelve_and_acknowledge_while_shelved_ignored():
    s, _ = run([*windows("FF"), Shelve(40.0, 3600.0)])
    s2, tr = step(s, Acknowledge(50.0))
    assert s2.state is S.SHELVED and tr == ()
    s3, tr = step(s, Unshelve(60.0))
    assert s3.state is S.UNACKNOWLEDGED and tr[0].event == "unshelve"


def test_shelve_is_capped_and_renewable():
    cfg = AlarmConfig(max_shelve_s=60.0)
    s, _ = run([Shelve(0.0, 3600.0)], cfg)
    assert s.shelved_until == 60.0
    s, tr = step(s, Shelve(30.0, 50.0), cfg)
    assert s.shelved_until == 80.0 and "renewed" in tr[0].cause


def test_out_of_service_round_trip():
    s, tr = run([RemoveFromService(0.0), *windows("FF"), Shelve(40.0, 10.0)])
    assert s.state is S.SUPPRESSED and [t.to_state for t in tr] == [S.SUPPRESSED]
    s, tr = step(s, ReturnToService(50.0))
    assert s.state is S.UNACKNOWLEDGED and tr[0].event == "return_to_service"


def test_chattering_counts_activations_in_span():
    cfg = AlarmConfig(off_delay=1, chatter_count=3, chatter_span_s=600.0)
    s, _ = run(windows("FFNFFNFF"), cfg)  # activations at 32, 80, 128
    assert len(s.activations) == 3 and s.chattering(cfg)
    s, _ = step(s, Window(900.0, False), cfg)
    assert s.activations == () and not s.chattering(cfg)


def test_flood_count():
    assert flood_count([0.0, 150.0, 650.0, 1300.0], now=700.0) == 2
    assert flood_count([], now=0.0) == 0


def test_status_round_trips_through_dict():
    s, _ = run([*windows("FFN"), Shelve(60.0, 100.0)])
    assert AlarmStatus.from_dict(s.to_dict()) == s


def test_bad_config_and_events():
    with pytest.raises(ParameterError, match="'on_count'"):
        AlarmConfig(on_count=4, on_window=3)
    with pytest.raises(ParameterError, match="'duration_s'"):
        Shelve(0.0, -1.0)
    with pytest.raises(ParameterError, match="'time'"):
        Window(float("nan"), True)


# --- properties ----------------------------------------------------------------------------

_kinds = st.sampled_from(["F", "N", "N", "F", "ack", "shelve", "unshelve", "oos", "rts", "tick"])


@st.composite
def event_sequences(draw):
    n = draw(st.integers(0, 60))
    t = 0.0
    out = []
    for _ in range(n):
        t += draw(st.sampled_from([0.0, 1.0, 16.0, 50.0, 400.0]))
        k = draw(_kinds)
        if k in "FN":
            out.append(Window(t, k == "F"))
        elif k == "ack":
            out.append(Acknowledge(t))
        elif k == "shelve":
            out.append(Shelve(t, draw(st.sampled_from([10.0, 100.0, 1000.0]))))
        elif k == "unshelve":
            out.append(Unshelve(t))
        elif k == "oos":
            out.append(RemoveFromService(t))
        elif k == "rts":
            out.append(ReturnToService(t))
        else:
            out.append(Tick(t))
    return out


configs = st.builds(
    AlarmConfig,
    on_count=st.integers(1, 2),
    on_window=st.integers(2, 4),
    off_delay=st.integers(1, 3),
    latching=st.booleans(),
)


def _check_invariants(s: AlarmStatus) -> None:
    assert isinstance(s.state, AlarmState)
    if s.state is S.NORMAL:
        assert not s.latched and not s.active
    if s.state is S.UNACKNOWLEDGED:
        assert s.active and s.latched and not s.acknowledged and s.raised_at is not None
    if s.state is S.ACKNOWLEDGED:
        assert s.active and s.latched and s.acknowledged
    if s.state is S.RTN_UNACKNOWLEDGED:
        assert not s.active and s.latched and not s.acknowledged
    if s.state is S.LATCHED:
        assert not s.active and s.latched and s.acknowledged
    assert (s.state is S.SHELVED) == (s.shelved_until is not None)
    assert s.normal_run >= 0


@settings(max_examples=300, deadline=None)
@given(events=event_sequences(), cfg=configs)
def test_no_sequence_reaches_an_undefined_state(events, cfg):
    s = initial_status()
    for ev in events:
        before = s
        s, tr = step(s, ev, cfg)
        _check_invariants(s)
        # transitions chain from the state before to the state after
        if tr:
            assert tr[0].from_state is before.state and tr[-1].to_state is s.state
            for a, b in itertools.pairwise(tr):
                assert a.to_state is b.from_state
            assert all(t.time == ev.time and t.cause for t in tr)
        else:
            assert s.state is before.state


@settings(max_examples=300, deadline=None)
@given(events=event_sequences(), on_window=st.integers(2, 4), off_delay=st.integers(1, 3))
def test_latched_alarm_never_clears_without_acknowledgement(events, on_window, off_delay):
    cfg = AlarmConfig(on_count=2, on_window=on_window, off_delay=off_delay, latching=True)
    s = initial_status()
    for ev in events:
        before = s
        s, tr = step(s, ev, cfg)
        if before.latched and not s.latched:
            assert isinstance(ev, Acknowledge)
            assert not before.active  # reset only once the condition has cleared
        for t in tr:
            if t.to_state is S.NORMAL and t.from_state in (
                S.UNACKNOWLEDGED,
                S.ACKNOWLEDGED,
                S.RTN_UNACKNOWLEDGED,
                S.LATCHED,
            ):
                assert t.event == "acknowledge"


@settings(max_examples=300, deadline=None)
@given(events=event_sequences(), cfg=configs)
def test_shelving_suppresses_annunciation_and_expires(events, cfg):
    s = initial_status()
    for ev in events:
        before = s
        s, tr = step(s, ev, cfg)
        if before.state is S.SHELVED:
            assert before.shelved_until is not None
            if ev.time >= before.shelved_until:
                assert tr and tr[0].event == "shelve_expired"
            elif not isinstance(ev, Unshelve):
                # no annunciation while on the shelf, whatever the verdicts
                assert s.state in (S.SHELVED, S.SUPPRESSED)
                assert all(t.to_state is not S.UNACKNOWLEDGED for t in tr)
        if s.state is S.SHELVED:
            assert s.shelved_until is not None and s.shelved_until > ev.time


@settings(max_examples=100, deadline=None)
@given(events=event_sequences(), cfg=configs)
def test_deterministic_and_resumable(events, cfg):
    a, ta = run(events, cfg)
    k = len(events) // 2
    mid, t1 = run(events[:k], cfg)
    b, t2 = run(events[k:], cfg, status=AlarmStatus.from_dict(mid.to_dict()))
    assert a == b and ta == t1 + t2
