"""Time you can trust: source stamps checked against the monitor's clock, memory bounded.

Reported cases, each reproduced (first the monitor without I/O, then over real OPC UA on
127.0.0.1): one input sample stamped a year (or an hour) ahead silenced a faulty valve,
every later sample being dropped as a clock step back; one sample of both signals a year
ahead filled a year on one grid (5 GB, MemoryError).
"""

from __future__ import annotations

import asyncio
import tracemalloc

import numpy as np
import pytest

from valvewatch.excitation import band_limited_uniform
from valvewatch.live import NE107, Store
from valvewatch.live.monitor import ValveMonitor
from valvewatch.valve import FaultSpec, simulate

from .test_monitor_core import T0, _cfg

DT = 0.1
YEAR = 365 * 86400.0


def _record(n, seed=4, fault_at=None):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    faults = [] if fault_at is None else [FaultSpec("pressure_offset", -8.0, fault_at)]
    y = simulate(u, faults=faults, noise_std=0.002, rng=g)
    return T0 + np.arange(n) * DT, 20 + 80 * u, y


def _run(mon, store, t, p, y, *, now_of=None, extra=(), chunk=40):
    """Feed the samples as a plant would (``extra``: (k, signal, stamp, value) sent right
    after sample k), with the monitor's clock ``now_of(k)``; commit after each chunk."""
    extra = {k: [(s, ts, v) for kk, s, ts, v in extra if kk == k] for k, *_ in extra}
    seen = []
    for a in range(0, t.size, chunk):
        for k in range(a, min(a + chunk, t.size)):
            now = None if now_of is None else now_of(k)
            mon.add("input", t[k], p[k], now=now)
            mon.add("position", t[k], y[k], now=now)
            for sig, ts, v in extra.get(k, ()):
                mon.add(sig, ts, v, now=now)
        mon.process()
        mon.commit(store, force=True)
        seen.append((min(a + chunk, t.size), mon.status, mon.reasons))
    return seen


def test_one_input_sample_a_year_ahead_is_refused_and_the_valve_stays_judged(tmp_path, small_model):
    model, rule = small_model
    n, fault_k = 3200, 1600
    t, p, y = _record(n, fault_at=fault_k)
    hostile = [(800, "input", t[800] + YEAR, 55.0)]  # one input sample, a year ahead
    mon = ValveMonitor(_cfg(model, rule))
    with Store(tmp_path / "s", create=True, monitor=True) as store:
        seen = _run(mon, store, t, p, y, now_of=lambda k: t[k] + 0.05, extra=hostile)
        h = store.history("V001")
        journal = store.journal("V001")
        alarm = store.state("V001").alarm
    assert mon.n_ahead == 1 and mon.n_backwards == 0
    # every window of the record judged, none lost to the stamp
    assert h["seq"].tolist() == list(range(1, n // 160 + 1))
    notes = [e for e in journal if e.event == "clock_ahead"]
    assert len(notes) == 1 and "input sample stamped" in notes[0].cause
    assert "ahead of the monitor's clock" in notes[0].cause
    # the window during which it was refused (samples 800..959) says so, the next does not
    w = {k: (s, r) for k, s, r in seen}
    assert w[960][0] is NE107.CHECK_FUNCTION
    assert w[960][1][0] == "1 sample refused: source time ahead of the monitor's clock"
    assert not any("refused" in r for r in w[1120][1])
    # the fault at sample 1600 still raises the alarm, within two windows of it
    assert alarm.raised_at is not None
    assert alarm.raised_at - t[fault_k] <= 2 * 160 * DT + 1e-6


def _scores(model, rule, t, p, y, *, replaced=None):
    """The monitor's pending windows (score, faulty, evidence) for the record, with the
    input sample ``replaced`` stamped a year ahead instead of its own time, as a plant
    with a hostile clock sends it (no other sample for that tick)."""
    mon = ValveMonitor(_cfg(model, rule))
    for k in range(t.size):
        mon.add("input", t[k] + (YEAR if k == replaced else 0.0), p[k], now=t[k] + 0.05)
        mon.add("position", t[k], y[k], now=t[k] + 0.05)
        if k % 40 == 39:
            mon.process()
    mon.process()
    return [(pw.verdict.score, pw.verdict.faulty, pw.evidence) for pw in mon.pending]


def test_the_hole_a_refused_sample_leaves_flags_no_window(tmp_path, small_model):
    """A year-ahead stamp replaces the tick's real input sample; the tick is bridged, at a
    step of the input, and the window holding it scores over the limit. The sample was
    refused: the window is Function check, "cannot tell", and not faulty, whereas the
    same samples with the real one flag none of its windows."""
    from valvewatch.detection import CommonThreshold
    from valvewatch.live._status import TrainingEnvelope, device_status
    from valvewatch.live.alarms import AlarmState

    model, _ = small_model
    rule = CommonThreshold(0.008)
    t, p, y = _record(1600, seed=1)
    k_hole = 1057  # an input step of 64 kPa: bridged, it is far off
    w = k_hole // 160
    clean = _scores(model, rule, t, p, y)
    hostile = _scores(model, rule, t, p, y, replaced=k_hole)
    assert not clean[w][1] and clean[w][0] < rule.threshold_
    assert hostile[w][0] > rule.threshold_  # the hole alone takes it over the limit
    assert [f for _, f, _ in hostile] == [f for _, f, _ in clean]
    ev = hostile[w][2]
    assert ev.refused_ahead == 1 and ev.cannot_tell
    assert sum(e.refused_ahead for _, _, e in hostile) == 1  # only the window with the hole
    r = device_status(
        alarm_state=AlarmState.NORMAL,
        alarm_active=False,
        evidence=ev,
        envelope=TrainingEnvelope(),
    )
    assert r.status is NE107.CHECK_FUNCTION
    assert any(x.startswith("cannot tell") for x in r.reasons)


def test_without_the_clock_check_a_year_ahead_stamp_blinds_the_valve(tmp_path, small_model):
    """What the issue reported: stamps taken as they are (no clock given), the samples
    after a year-ahead one are dropped as a clock step back."""
    model, rule = small_model
    t, p, y = _record(2400, fault_at=1200)
    hostile = [(800, "input", t[800] + YEAR, 55.0)]
    mon = ValveMonitor(_cfg(model, rule))
    with Store(tmp_path / "s", create=True, monitor=True) as store:
        _run(mon, store, t, p, y, extra=hostile)
        alarm = store.state("V001").alarm
    assert mon.n_backwards == 2400 - 801  # every later input sample
    assert alarm.raised_at is None  # the faulty valve never alarms


@pytest.mark.parametrize("clock", [False, True])
@pytest.mark.slow
def test_a_year_of_stamps_between_two_samples_costs_no_grid(tmp_path, small_model, clock):
    """Both signals jump a year ahead (taken as they are, or after the clock too has
    moved on): the year between is a gap, passed over, not a year of grid points."""
    model, rule = small_model
    t, p, y = _record(2000)
    t2 = t.copy()
    t2[1000:] += YEAR
    mon = ValveMonitor(_cfg(model, rule))
    tracemalloc.start()
    try:
        with Store(tmp_path / "s", create=True, monitor=True) as store:
            _run(mon, store, t2, p, y, now_of=(lambda k: t2[k]) if clock else None)
            h = store.history("V001")
            gaps = [e for e in store.journal("V001") if e.event == "gap"]
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    # 6 windows before the jump and 6 after it (a gap restarts the detector)
    assert len(h) == 12 and h["seq"].tolist() == list(range(1, 13))
    assert len(gaps) == 1 and "detector restarted" in gaps[0].cause
    assert peak < 50e6, peak  # a year at 0.1 s would be 315 million grid points


def test_a_silent_signal_does_not_let_the_other_pile_up(small_model):
    """The input goes Bad for an hour while the position streams on: the position is
    judged up to a lag with the input missing, and keeps no more than that waiting."""
    model, rule = small_model
    t, p, y = _record(40000)
    mon = ValveMonitor(_cfg(model, rule))
    most = 0
    for k in range(t.size):
        mon.add("input", t[k], p[k], good=not 2000 <= k < 38000)
        mon.add("position", t[k], y[k])
        if k % 100 == 0:
            mon.process()
            most = max(most, len(mon._tracks[1].t))
    mon.process()
    assert most <= 60.0 / DT + 200  # the lag (60 s) and one chunk between calls
    gap_notes = [c for _, e, c in mon._notes if e == "gap"]
    assert len(gap_notes) == 1
    assert len(mon.pending) >= 12 + 10  # before the hour, and after the input returned


def test_a_stored_last_sample_time_far_ahead_is_not_resumed_from(small_model):
    from dataclasses import replace

    from valvewatch.live.store import ValveState

    model, rule = small_model
    st = replace(ValveState("V001"), last_sample_time=T0 + YEAR)
    mon = ValveMonitor(_cfg(model, rule), st, now=T0)
    assert mon.last_time is None
    assert mon.add("input", T0, 50.0, now=T0)  # not "a clock step back"
    assert [e for _, e, _ in mon._notes] == ["clock_ahead"]


MONITOR_CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"
reconnect_min_s = 0.2
reconnect_max_s = 1.0

[store]
path = "store"
flush_s = 0.5
{valves}
"""


def _vm_hwm_mb(pid):
    """The peak resident memory of process ``pid`` so far, MB (Linux)."""
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    raise AssertionError("no VmHWM")


@pytest.fixture
def physical_model_file(tmp_path, small_model):
    """The small model with the healthy valve's physical fit, as ``train`` stores it (so
    the monitor diagnoses the faulty windows)."""
    import copy

    from valvewatch.detection import detector_config
    from valvewatch.diagnosis import identify_valve
    from valvewatch.model import ValveModel

    g = np.random.default_rng(0)  # the record the small model was trained on
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m, rule = small_model
    path = tmp_path / "v.json"
    ValveModel(
        copy.deepcopy(m),
        detector=detector_config(rule, window=160, dt=0.1),
        physical_fit=identify_valve(u, y, 0.1, rng=0).to_dict(),
    ).save(path)
    return path


@pytest.mark.slow
def test_the_monitor_with_year_ahead_samples_over_opc_ua(tmp_path, physical_model_file):
    """What the issue asks to show: a plant whose V002 (a valve with a fault) sends one
    input sample a year ahead and whose V003 sends one sample of both signals a year
    ahead; the monitor (the command, in its own process, diagnosing V002's faulty
    windows) raises V002's alarm within two windows of its fault, keeps judging every
    valve, and stays under 300 MB over 400 simulated seconds."""
    pytest.importorskip("asyncua")
    import os
    import signal
    import sys
    from pathlib import Path

    from valvewatch.live._plant import PlantFault, PlantSimulator
    from valvewatch.live.opcua._simplant import SimPlantServer

    from .helpers import wait_until
    from .test_service import VALVE

    fault_s, hostile_s, run_s = 80.0, 40.0, 400.0
    src = Path(__file__).resolve().parents[2] / "src"
    code = "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"

    async def scenario():
        sim = PlantSimulator(
            3, dt=DT, noise_std=0.002, faults=[PlantFault("V002", "offset", -8.0, fault_s)], rng=9
        )
        steps = [
            ("V002", "Input", hostile_s, YEAR),
            ("V003", "Input", hostile_s, YEAR),
            ("V003", "Position", hostile_s, YEAR),
        ]
        plant = SimPlantServer(
            sim, "opc.tcp://127.0.0.1:0", speed=10.0, duration_s=run_s, clock_steps=steps
        )
        await plant.start()
        valves = "".join(VALVE.format(name=n) for n in sim.names)
        cfg = tmp_path / "monitor.toml"
        cfg.write_text(MONITOR_CONFIG.format(endpoint=plant.endpoint, valves=valves))
        proc = await asyncio.create_subprocess_exec(
            sys.executable, "-c", code, "monitor", str(cfg),
            stdout=asyncio.subprocess.DEVNULL,
            stderr=asyncio.subprocess.PIPE,
            env={**os.environ, "PYTHONPATH": str(src)},
        )  # fmt: skip
        try:
            while True:  # until it has subscribed
                line = (await asyncio.wait_for(proc.stderr.readline(), 90)).decode()
                assert line, "the monitor ended before subscribing"
                if "subscribed" in line:
                    break
            await plant.run(duration_s=run_s)
            last = plant.source_time(plant.samples_published - 1)

            def judged_to_the_end():
                with Store(tmp_path / "store") as s:
                    return all(
                        (st := s.state(v)) is not None
                        and st.last_sample_time is not None
                        and st.last_sample_time > last - 2 * 160 * DT
                        for v in sim.names
                    )

            await wait_until(judged_to_the_end, "every valve's windows to the end", timeout=60)
            peak_mb = _vm_hwm_mb(proc.pid)
            proc.send_signal(signal.SIGTERM)
            assert await asyncio.wait_for(proc.wait(), 30) == 0
        finally:
            if proc.returncode is None:
                proc.kill()
                await proc.wait()
            await plant.stop()
        return plant.start_time, peak_mb

    start, peak_mb = asyncio.run(asyncio.wait_for(scenario(), 240))
    print(f"the monitor's peak resident memory: {peak_mb:.0f} MB")
    assert peak_mb < 300, peak_mb
    with Store(tmp_path / "store") as s:
        h = s.history()
        for v in ("V001", "V002", "V003"):
            hv = h[h["valve"] == v]
            # numbered once each, and judged on both sides of the hostile stamps
            assert hv["seq"].tolist() == list(range(1, len(hv) + 1))
            assert len(hv) >= run_s / 16 - 2
        for v in ("V002", "V003"):
            notes = [e.cause for e in s.journal(v) if e.event == "clock_ahead"]
            assert notes and all("ahead of the monitor's clock" in c for c in notes)
            hv = h[h["valve"] == v]
            ends = (hv["end_time"].map(lambda x: x.timestamp()) - start).to_numpy()
            # the window during which the sample was refused is Function check
            k = int(np.searchsorted(ends, hostile_s, side="right"))
            assert hv["status"].iloc[k] == "check_function", hv[["end_time", "status"]]
            # the window with the refused sample's hole is not faulty (both are healthy then)
            assert not hv["faulty"].iloc[k], hv[["end_time", "score", "faulty"]]
        v2 = h[h["valve"] == "V002"]
        assert v2["faulty"].any() and v2.loc[v2["faulty"], "diagnosis_fault"].notna().all()
        raised = s.state("V002").alarm.raised_at
        assert raised is not None and 0 < raised - (start + fault_s) <= 2 * 16.0 + 1e-6
        assert s.state("V001").alarm.raised_at is None
        assert s.state("V003").alarm.raised_at is None


def test_the_window_of_a_refused_sample_is_stored_as_a_signal_problem(tmp_path, small_model):
    """The window the hole of a refused sample took over its limit is neither faulty nor
    normal in the store: its verdict is ``signal problem``; the others keep theirs."""
    from valvewatch.detection import CommonThreshold

    model, _ = small_model
    t, p, y = _record(1600, seed=1)
    k_hole = 1057  # as above: the hole alone takes its window over the limit
    mon = ValveMonitor(_cfg(model, CommonThreshold(0.008)))
    with Store(tmp_path / "s", create=True, monitor=True) as store:
        for k in range(t.size):
            mon.add("input", t[k] + (YEAR if k == k_hole else 0.0), p[k], now=t[k] + 0.05)
            mon.add("position", t[k], y[k], now=t[k] + 0.05)
            if k % 40 == 39:
                mon.process()
                mon.commit(store, force=True)
        h = store.history("V001")
    words = h["verdict"].tolist()
    clean = [
        "faulty" if f else "normal" for _, f, _ in _scores(model, CommonThreshold(0.008), t, p, y)
    ]
    w = k_hole // 160
    assert clean[w] == "normal" and words[w] == "signal problem" and not h["faulty"].iloc[w]
    assert words[:w] + words[w + 1 :] == clean[:w] + clean[w + 1 :]
