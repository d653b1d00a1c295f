"""The monitor gives the routine-data verdicts ``detect`` gives, window by window.

A closed-loop record (the paper's valve in a PI loop, 1 s samples) with a friction fault
from part-way on, judged by a model trained on a healthy closed-loop hour: fed to the
monitor in irregular chunks, every window's verdict (normal, faulty, not enough
excitation, outside the trained envelope, signal problem) is ``detect``'s for that
window, and only the faulty ones count toward the alarm.
"""

from __future__ import annotations

import asyncio
from dataclasses import replace

import numpy as np
import pytest

from valvewatch.closedloop import (
    Historian,
    LoadDisturbance,
    SetpointSchedule,
    paper_valve,
    simulate_loop,
)
from valvewatch.data import Dataset
from valvewatch.diagnosis import SegmentJudge
from valvewatch.live import AlarmConfig, Store, TrainingEnvelope
from valvewatch.live.config._config import ValveConfig
from valvewatch.live.monitor import ValveMonitor, process_many
from valvewatch.ne107 import NE107
from valvewatch.pipeline import (
    TrainingSettings,
    detect_record,
    routine_detector,
    train_valve_model,
)
from valvewatch.valve import FaultSpec, ValveParams

T0 = 1_797_292_800.0
FAST = TrainingSettings(
    na=1, nb=1, nk=1, n_du=0, sigmoids=2, starts=1, average=1, references=2, seed=0
)
#: The fault's onset, s: the record's second half is faulty.
ONSET = 1800


def _loop(seconds, seed, faults=(), setpoint=None, load=0.1, **historian):
    return simulate_loop(
        seconds,
        dt=1.0,
        valve=paper_valve(ValveParams(), list(faults)),
        setpoint=SetpointSchedule() if setpoint is None else setpoint,
        load=LoadDisturbance(walk_std=load),
        historian=Historian(position_noise_std=0.002, **historian),
        rng=seed,
    )


def _dataset(rec):
    """The record normalised as the monitor normalises what it receives (input 20..100
    kPa), with its engineering input kept beside it (``kpa``) to be published."""
    kpa = np.asarray(rec.pressure_kpa, dtype=np.float64)
    ds = Dataset(u=(kpa - 20.0) / (100.0 - 20.0), y=np.asarray(rec.position), dt=1.0,
                 time_s=T0 + np.asarray(rec.time_s))  # fmt: skip
    return ds, kpa


@pytest.fixture(scope="module")
def routine_model():
    train, val = _dataset(_loop(3600.0, 1))[0].hold_out(0.25, FAST.min_piece)
    model = train_valve_model(train, val, FAST).model
    assert model.routine is not None
    return model


def faulty_loop():
    """An hour with a friction fault from ONSET on, setpoint steps every 150 s but for a
    still stretch (600..1500 s), spikes and two frozen minutes: windows normal, faulty
    and signal problem."""
    g = np.random.default_rng(5)
    times = [float(t) for t in range(150, 3600, 150) if not 600 <= t < 1500]
    levels = tuple(float(v) for v in g.uniform(35.0, 65.0, len(times)))
    sp = SetpointSchedule(times_s=tuple(times), values=levels, interval_s=None)
    faults = [FaultSpec("friction", 0.07, ONSET)]
    return _loop(3600.0, 8, faults, setpoint=sp, load=0.02, spike_fraction=0.005,
                 frozen_per_hour=2.0, frozen_s=60.0)  # fmt: skip


@pytest.fixture(scope="module")
def faulty_record():
    return _dataset(faulty_loop())


def routine_cfg(model, name="V001"):
    """A valve of ``model`` as the service configures it (kPa input, position 0..1)."""
    rule, window, _ = model.rule()
    return ValveConfig(
        name=name,
        model_path="v.json",
        input=f"ns=2;s=Plant/{name}/Input",
        position=f"ns=2;s=Plant/{name}/Position",
        input_range=(20.0, 100.0),
        position_range=(0.0, 1.0),
        dt=1.0,
        window=window,
        max_gap_s=3.0,
        resample="linear",
        stale_after_s=20.0,
        envelope=TrainingEnvelope(),
        alarm=AlarmConfig(),
        predictor=model.network,
        rule=rule,
        model=model,
    )


def detect_verdicts(model, ds):
    """``detect``'s verdict and faulty flag of every window of ``ds``."""
    found = detect_record(model, ds, routine=True)
    rows = found.windows()
    return [r["verdict"] for r in rows], found.result.faulty.tolist()


def _feed(mon, record, seed=0):
    ds, p = record
    t, y = np.asarray(ds.time_s), np.asarray(ds.y)
    rng = np.random.default_rng(seed)
    k = 0
    while k < t.size:  # irregular chunks, as a subscription delivers them
        m = int(rng.integers(1, 300))
        for i in range(k, min(k + m, t.size)):
            mon.add("input", float(t[i]), float(p[i]))
            mon.add("position", float(t[i]), float(y[i]))
        yield
        k += m


def test_the_monitor_gives_detects_verdict_for_every_window(routine_model, faulty_record):
    want, want_faulty = detect_verdicts(routine_model, faulty_record[0])
    assert {"faulty", "normal", "signal problem"} <= set(want)
    assert want.index("faulty") >= ONSET // 160 - 1  # and the fault only after its onset
    mon = ValveMonitor(routine_cfg(routine_model))
    for _ in _feed(mon, faulty_record):
        mon.process()
    got = mon.pending
    assert [pw.verdict_word for pw in got] == want
    assert [pw.verdict.faulty for pw in got] == want_faulty
    not_judged = [pw for pw in got if pw.verdict_word not in ("normal", "faulty")]
    assert all(pw.evidence.not_judged == pw.verdict_word for pw in not_judged)


def test_many_valves_stepped_together_give_the_same_verdicts(
    routine_model, faulty_record, tmp_path
):
    """process_many (the service's batch) and the store keep the routine verdicts; the
    windows that cannot tell never raise the alarm."""
    want, _ = detect_verdicts(routine_model, faulty_record[0])
    mons = [ValveMonitor(routine_cfg(routine_model, f"V00{i}")) for i in (1, 2)]
    feeds = [_feed(m, faulty_record, seed=i) for i, m in enumerate(mons)]
    for _ in zip(*feeds, strict=False):
        process_many(mons)
    for m in mons:  # the longer feed's rest
        process_many([m])
    store = Store(tmp_path / "s", create=True, monitor=True)
    for m in mons:
        assert [pw.verdict_word for pw in m.pending] == want
        records, _ = m.commit(store)
        assert [r.verdict_word for r in records] == want
        first_faulty = want.index("faulty")
        assert all(not r.faulty for r in records[:first_faulty])
        untold = [r for r in records if r.verdict_word == "signal problem"]
        assert untold and all(r.status is NE107.CHECK_FUNCTION for r in untold)


def test_a_resumed_monitor_restarts_the_physical_model_on_the_samples_it_kept(
    routine_model, faulty_record, tmp_path
):
    """After a restart in mid-segment the windows are judged as ``detect`` judges the
    record that starts at the samples the monitor kept (its last two windows)."""
    ds, kpa = faulty_record
    cfg = routine_cfg(routine_model)
    t, y = np.asarray(ds.time_s), np.asarray(ds.y)
    half = 1700
    store = Store(tmp_path / "s", create=True, monitor=True)
    mon = ValveMonitor(cfg)
    for i in range(half):
        mon.add("input", float(t[i]), float(kpa[i]))
        mon.add("position", float(t[i]), float(y[i]))
    mon.process()
    recs, _ = mon.commit(store, now=1.0)
    kept = mon._buf_start  # the segment index of the first sample kept
    store.close()
    store = Store(tmp_path / "s", monitor=True)
    again = ValveMonitor(cfg, store.state("V001"))
    for i in range(half, t.size):
        again.add("input", float(t[i]), float(kpa[i]))
        again.add("position", float(t[i]), float(y[i]))
    again.process()
    store.close()
    got = [pw.verdict_word for pw in again.pending]
    w = cfg.window
    assert 0 < kept < len(recs) * w and len(recs) + len(got) == t.size // w
    # the physical model started at sample `kept`, the windows on the segment's grid
    judge = SegmentJudge(replace(routine_detector(routine_model.routine), window=w))
    judge.add(ds.u[kept:], ds.y[kept:])
    starts = range(len(recs) * w, t.size - w + 1, w)
    want = [judge.judge(a - kept, a - kept + w).verdict for a in starts]
    assert got == want and "faulty" in got
    # and from a few windows on, the physical model has forgotten where it started
    whole, _ = detect_verdicts(routine_model, ds)
    assert got[3:] == whole[len(recs) + 3 :]


def test_a_model_without_the_section_keeps_the_rules_verdicts(routine_model, faulty_record):
    plain = routine_model.replace(routine=None)
    mon = ValveMonitor(routine_cfg(plain))
    assert mon.routine is None
    for _ in _feed(mon, faulty_record):
        mon.process()
    found = detect_record(plain, faulty_record[0], routine=True)
    assert [pw.verdict.faulty for pw in mon.pending] == found.result.faulty.tolist()
    assert all(pw.verdict_word is None for pw in mon.pending)


class _Recorded:
    """One recorded valve played back (what sim-plant's server takes from its simulator:
    ``names``, ``dt`` and ``next_block``)."""

    def __init__(self, kpa, position, dt):
        self.names, self.dt = ["V001"], float(dt)
        self._p, self._y, self._k = kpa, position, 0

    def next_block(self, n):
        from valvewatch.live._plant import PlantBlock

        a, self._k = self._k, self._k + n
        return PlantBlock(a, self._p[None, a : a + n], self._y[None, a : a + n])


CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"

[store]
path = "store"
flush_s = 0.5

[[valve]]
name = "V001"
model = "v.json"
input = "Plant/V001/Input"
position = "ns=2;s=Plant/V001/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 1.0]
"""


async def _serve_and_monitor(tmp_path, ds, kpa):
    from valvewatch.live.config._config import load_config
    from valvewatch.live.opcua._service import MonitorService
    from valvewatch.live.opcua._simplant import SimPlantServer

    from .helpers import all_arrived, wait_until

    n = ds.n_samples
    plant = _Recorded(kpa, np.asarray(ds.y, dtype=np.float64), ds.dt)
    srv = SimPlantServer(plant, "opc.tcp://127.0.0.1:0", speed=400.0, duration_s=n * ds.dt)
    await srv.start()
    (tmp_path / "monitor.toml").write_text(CONFIG.format(endpoint=srv.endpoint))
    service = MonitorService(load_config(tmp_path / "monitor.toml"))
    task = asyncio.ensure_future(service.run(handle_signals=False))
    try:
        await wait_until(lambda: service.connected, "the monitor to subscribe", timeout=20)
        await srv.run(samples=n)
        await wait_until(all_arrived(service, srv.source_time(n - 1)), "the last samples",
                         timeout=60)  # fmt: skip
    finally:
        service.stop()
        await asyncio.wait_for(task, 20)
        await srv.stop()
    return service


@pytest.mark.slow
def test_over_opc_ua_every_window_gets_detects_verdict(routine_model, faulty_record, tmp_path):
    """The record served by a real OPC UA server on 127.0.0.1 (port 0) and monitored by
    the service: every stored window's verdict is ``detect``'s for that window."""
    pytest.importorskip("asyncua")
    ds, kpa = faulty_record
    routine_model.replace(data_mapping=None).save(tmp_path / "v.json")
    want, want_faulty = detect_verdicts(routine_model, ds)
    service = asyncio.run(asyncio.wait_for(_serve_and_monitor(tmp_path, ds, kpa), 180))
    assert service.monitors["V001"].routine is not None
    with Store(tmp_path / "store") as s:
        h = s.history()
        assert h["seq"].tolist() == list(range(1, len(want) + 1))
        assert h["verdict"].tolist() == want
        assert h["faulty"].tolist() == want_faulty
