"""ValveMonitor on a recorded stream equals `detect` on the same samples written to a file."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from valvewatch.data import read_dataset
from valvewatch.detection import detect
from valvewatch.live import AlarmConfig, AlarmState, Store, TrainingEnvelope
from valvewatch.live.config._config import ValveConfig
from valvewatch.live.monitor._monitor import ValveMonitor
from valvewatch.valve import FaultSpec, simulate

T0 = 1_797_292_800.0


def _cfg(model, rule, **kw):
    base = dict(
        name="V001",
        model_path="v.json",
        input="ns=2;s=Plant/V001/Input",
        position="ns=2;s=Plant/V001/Position",
        input_range=(20.0, 100.0),
        position_range=(0.0, 1.0),
        dt=0.1,
        window=160,
        max_gap_s=0.3,
        resample="linear",
        stale_after_s=10.0,
        envelope=TrainingEnvelope(),
        alarm=AlarmConfig(),
        predictor=model,
        rule=rule,
    )
    base.update(kw)
    return ValveConfig(**base)


def _stream(n=3000, seed=3):
    g = np.random.default_rng(seed)
    from valvewatch.excitation import band_limited_uniform

    u = band_limited_uniform(n, rng=g)
    y = simulate(u, faults=[FaultSpec("pressure_offset", -8.0, 1700)], noise_std=0.002, rng=g)
    t = T0 + np.arange(n) * 0.1
    p = 20 + 80 * u
    bad_p = np.zeros(n, bool)
    bad_y = np.zeros(n, bool)
    bad_p[[100, 101, 900]] = True  # short outages: bridged
    bad_y[[400, 1201]] = True
    keep = np.ones(n, bool)
    keep[1000:1030] = False  # a 3 s hole: a gap, a new segment
    return t[keep], p[keep], y[keep], bad_p[keep], bad_y[keep]


def test_stream_equals_detect_on_the_file(tmp_path, small_model):
    model, rule = small_model
    t, p, y, bad_p, bad_y = _stream()
    f = tmp_path / "rec.csv"
    pd.DataFrame(
        {
            "time_s": t,
            "pressure_kpa": np.where(bad_p, np.nan, p),
            "position": np.where(bad_y, np.nan, y),
        }
    ).to_csv(f, index=False)
    rec = read_dataset(f, max_gap=0.3, dt=0.1)  # the model's dt, as the monitor uses
    batch = detect(model, rec.u, rec.y, rule, window=160, segments=rec.segments)
    assert len(rec.segments) == 2 and batch.n_windows > 10

    mon = ValveMonitor(_cfg(model, rule))
    rng = np.random.default_rng(0)
    k = 0
    while k < t.size:  # arrival in irregular chunks, the two signals interleaved
        m = int(rng.integers(1, 50))
        for i in range(k, min(k + m, t.size)):
            mon.add("input", t[i], p[i], good=not bad_p[i])
        for i in range(k, min(k + m, t.size)):
            mon.add("position", t[i], y[i], good=not bad_y[i])
        mon.process()
        k += m
    got = mon.pending
    want_start = np.asarray(rec.time_s)[batch.energies.start]
    assert len(got) == batch.n_windows
    np.testing.assert_allclose([w.start_time - T0 for w in got], want_start - T0, atol=1e-6)
    np.testing.assert_allclose(
        [w.verdict.energy_residual for w in got], batch.energies.residual, rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose([w.verdict.score for w in got], batch.score, rtol=1e-9)
    assert [w.verdict.faulty for w in got] == batch.faulty.tolist()
    assert any(w.verdict.faulty for w in got) and not all(w.verdict.faulty for w in got)


def test_commit_alarm_and_resume(tmp_path, small_model):
    model, rule = small_model
    t, p, y, _, _ = _stream()
    cfg = _cfg(model, rule)
    store = Store(tmp_path / "s", create=True, monitor=True)
    mon = ValveMonitor(cfg)
    half = 1500
    for i in range(half):
        mon.add("input", t[i], p[i])
        mon.add("position", t[i], y[i])
    mon.process()
    recs, trans = mon.commit(store, now=1.0)
    assert [r.seq for r in recs] == list(range(1, len(recs) + 1))
    assert all(r.end_time - r.start_time == pytest.approx(16.0) for r in recs)
    assert all(r.residual_rms_pct == pytest.approx(100 * math.sqrt(r.energy_residual / 160))
               for r in recs)  # fmt: skip
    st = store.state("V001")
    assert st.window_seq == len(recs) and st.last_sample_time == pytest.approx(t[half - 1])
    assert [n.event for n in store.journal("V001")].count("gap") == 1  # the 3 s hole
    store.close()

    # a new monitor resumes: the stream continues with no gap, so the detector does too
    store = Store(tmp_path / "s", monitor=True)
    mon2 = ValveMonitor(cfg, store.state("V001"))
    uninterrupted = ValveMonitor(cfg)
    for m in (mon2, uninterrupted):
        for i in range(half - 5 if m is mon2 else 0, t.size):  # replayed samples are dropped
            m.add("input", t[i], p[i])
            m.add("position", t[i], y[i])
        m.process()
    tail = [w.verdict.score for w in uninterrupted.pending][len(recs) :]
    assert [w.verdict.score for w in mon2.pending] == pytest.approx(tail, rel=1e-9)
    recs2, trans2 = mon2.commit(store, now=2.0)
    assert recs2[0].seq == len(recs) + 1
    h = store.history("V001")
    assert h["seq"].tolist() == list(range(1, len(recs) + len(recs2) + 1))
    # the -8 kPa offset from sample 1700 raises the alarm
    st = store.state("V001")
    assert st.alarm.state is AlarmState.UNACKNOWLEDGED
    assert st.status.name == "MAINTENANCE_REQUIRED"
    raised = next(x for x in trans + trans2 if x.to_state is AlarmState.UNACKNOWLEDGED)
    assert raised.time > t[1700] and raised.time < t[1700] + 3 * 16.0 + 16.0
    store.close()


def test_operator_ack_is_not_overwritten(tmp_path, small_model):
    from valvewatch.live import Acknowledge

    model, rule = small_model
    t, p, y, _, _ = _stream()
    store = Store(tmp_path / "s", create=True, monitor=True)
    mon = ValveMonitor(_cfg(model, rule))
    for i in range(2500):
        mon.add("input", t[i], p[i])
        mon.add("position", t[i], y[i])
        if i % 300 == 0:
            mon.process()
            mon.commit(store)
    mon.process()
    mon.commit(store)
    assert store.state("V001").alarm.state is AlarmState.UNACKNOWLEDGED
    store.operator_event("V001", Acknowledge(t[2500], by="op"))
    for i in range(2500, t.size):
        mon.add("input", t[i], p[i])
        mon.add("position", t[i], y[i])
    mon.process()
    mon.commit(store)
    assert store.state("V001").alarm.state is AlarmState.ACKNOWLEDGED
    store.close()


def test_bad_and_backwards_samples_are_counted(small_model):
    model, rule = small_model
    mon = ValveMonitor(_cfg(model, rule))
    mon.add("input", T0, 50.0)
    mon.add("input", T0 + 0.1, 50.0)
    mon.add("input", T0 + 0.05, 50.0)  # back in time
    mon.add("input", T0 + 0.2, math.nan)
    mon.add("position", T0, 0.5, good=False)
    assert mon.n_backwards == 1 and mon.n_bad == 2


@pytest.mark.parametrize("t0", [1797357019.700227, 1797292800.0, 1797357179.600227, 12.3])
def test_every_grid_point_is_resolved_at_unix_times(small_model, t0):
    model, rule = small_model
    mon = ValveMonitor(_cfg(model, rule))
    n = 1600
    for k in range(n):
        t = t0 + k * 0.1
        mon.add("input", t, 50.0 + 10 * math.sin(k / 7))
        mon.add("position", t, 0.5)
    mon.process()
    assert mon.last_time == pytest.approx(t0 + (n - 1) * 0.1, abs=1e-6)
    assert len(mon.pending) == n // 160


def test_preview_shows_what_the_commit_writes(tmp_path, small_model):
    from valvewatch.live import Acknowledge

    model, rule = small_model
    t, p, y, _, _ = _stream()
    store = Store(tmp_path / "s", create=True, monitor=True)
    mon = ValveMonitor(_cfg(model, rule))
    assert mon.preview() == (mon.alarm, mon.status, mon.reasons, None)  # nothing pending
    for lo, hi in ((0, 2200), (2200, 2600)):
        for i in range(lo, hi):
            mon.add("input", t[i], p[i])
            mon.add("position", t[i], y[i])
        mon.process()
        alarm, status, reasons, last = mon.preview()
        if lo == 0:
            assert store.state("V001") is None  # the preview wrote nothing
        recs, _ = mon.commit(store)
        st = store.state("V001")
        assert (alarm, status, reasons) == (st.alarm, st.status, st.reasons)
        assert last == recs[-1]
    assert status.name == "MAINTENANCE_REQUIRED"  # the offset from sample 1700
    # an acknowledgement through the store (another process) after the preview: the
    # commit follows the store, and the monitor's copy catches up
    for i in range(2600, t.size):
        mon.add("input", t[i], p[i])
        mon.add("position", t[i], y[i])
    mon.process()
    assert mon.preview()[0].state is AlarmState.UNACKNOWLEDGED
    store.operator_event("V001", Acknowledge(t[2600], by="op"))
    mon.commit(store)
    assert mon.alarm.state is AlarmState.ACKNOWLEDGED
    assert mon.preview()[0].state is AlarmState.ACKNOWLEDGED
    store.close()


def test_a_diagnosis_attached_after_the_status_was_shown_is_committed(tmp_path, small_model):
    # the commit reuses the judgement made to show the status only while nothing it was
    # made from has changed: a diagnosis attached in between must reach the store
    from valvewatch.live.monitor._diagnosis import WindowDiagnosis

    model, rule = small_model
    t, p, y, _, _ = _stream()
    mon = ValveMonitor(_cfg(model, rule))
    for i in range(t.size):
        mon.add("input", t[i], p[i])
        mon.add("position", t[i], y[i])
    mon.process()
    faulty = [pw for pw in mon.pending if pw.verdict.faulty]
    assert faulty
    _, _, _, shown = mon.preview()
    assert shown is not None and shown.diagnosis_fault is None
    again = mon.preview()[3]
    assert again is shown  # nothing changed: the same judgement
    d = WindowDiagnosis("pressure_offset", -8.0, "kPa", "an input offset of about -8 kPa")
    for pw in faulty:
        mon.set_diagnosis(pw, d)
    job, _ = mon.prepare_commit(now=1.0)
    # what the monitor shows from now on (its own judgement) carries the diagnosis ...
    assert mon.diagnosis_text == "an input offset of about -8 kPa"
    # ... and so does the store (judged again from the stored alarm)
    store = Store(tmp_path / "s", create=True, monitor=True)
    res = job.run(store)
    mon.committed(res)
    assert [r.diagnosis_fault for r in res.records if r.faulty] == ["pressure_offset"] * len(faulty)
    store.close()
