"""An alarm's cause in the valve's words, its action and onset, and its diagnosis never
dropped for time (queued, journaled when done)."""

from __future__ import annotations

import asyncio
import concurrent.futures
import copy
import threading

import numpy as np
import pytest

from valvewatch.detection import detector_config
from valvewatch.diagnosis import identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.live import Store, ValveMonitor
from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.alarms import ScoredWindow, estimate_onset
from valvewatch.live.config._config import load_config
from valvewatch.live.monitor import DiagnosisQueue
from valvewatch.live.monitor import _monitor as monitor_module
from valvewatch.model import ValveModel
from valvewatch.valve import simulate

CONFIG = """
[source]
endpoint = "opc.tcp://127.0.0.1:4840"
namespace = "urn:valvewatch:sim-plant"

[store]
path = "store"

[alarm]
on_count = 2
on_window = 3

[[valve]]
name = "V001"
model = "p.json"
input = "Plant/V001/Input"
position = "ns=2;s=Plant/V001/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
"""

T0 = 1.8e9
WINDOW_S = 16.0


@pytest.fixture(scope="module")
def physical_model(small_model):
    g = np.random.default_rng(0)  # the record the small model was trained on
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m, rule = small_model
    return ValveModel(
        copy.deepcopy(m),
        detector=detector_config(rule, window=160, dt=0.1),
        physical_fit=identify_valve(u, y, 0.1, rng=0).to_dict(),
    )


@pytest.fixture
def cfg(tmp_path, physical_model):
    physical_model.save(tmp_path / "p.json")
    (tmp_path / "m.toml").write_text(CONFIG)
    return load_config(tmp_path / "m.toml")


def _plant(kind="friction", size=0.10, start_s=40.0, rng=11):
    faults = [PlantFault("V001", kind, size, start_s)]
    return PlantSimulator(1, dt=0.1, noise_std=0.002, faults=faults, rng=rng)


def _add(mon, sim, k, n=200):
    b = sim.next_block(n)
    for j in range(n):
        t = T0 + (k + j) * sim.dt
        mon.add("input", t, float(b.pressure_kpa[0, j]))
        mon.add("position", t, float(b.position_pct[0, j]))
    mon.process()
    return k + n


def _run(mon, store, sim, blocks, *, diagnose=True):
    """Feed ``blocks`` blocks of 200 samples, committing each; return the transitions."""
    out, k = [], 0
    for _ in range(blocks):
        k = _add(mon, sim, k)
        if diagnose:
            mon.diagnose_pending()
        out += mon.commit(store)[1]
    return out


def test_a_raise_says_the_valves_condition_its_action_and_onset(cfg):
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        tr = _run(mon, store, _plant(), 8)
        (a,) = store.alarms()
        row = next(e for e in store.journal("V001") if e.to_state == "unacknowledged")
    (up,) = [t for t in tr if t.to_state.value == "unacknowledged"]
    assert up.condition.startswith("friction rose from 5.0 % to about 1")
    assert up.condition.endswith("% of stroke") and "probability" not in up.condition
    assert up.cause.endswith("(on-delay)")  # the state machine's sentence, unchanged
    assert a["cause"] == up.condition and a["detail"] == up.cause
    assert a["action"] == "check the packing, lubricate the stem"
    assert row.condition == up.condition and row.fault == "friction"
    assert a["onset"] is not None and up.onset is not None
    assert T0 + 40.0 <= up.onset <= up.time


@pytest.mark.parametrize(
    ("kind", "size", "start_s", "words"),
    [
        ("friction", 0.10, 40.0, "friction rose"),
        ("friction", 0.12, 70.0, "friction rose"),
        ("offset", -8.0, 56.0, "input pressure about"),
    ],
)
def test_the_onset_is_never_before_the_true_start_and_within_two_windows(
    cfg, kind, size, start_s, words
):
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        tr = _run(mon, store, _plant(kind, size, start_s), 10)
    (up,) = [t for t in tr if t.to_state.value == "unacknowledged"]
    assert up.condition.startswith(words)
    assert T0 + start_s <= up.onset <= T0 + start_s + 2 * WINDOW_S


def test_onset_walks_back_over_the_run_above_the_healthy_level():
    def ws(scores):
        return [ScoredWindow(16.0 * i, 16.0 * (i + 1), s, s > 1.0) for i, s in enumerate(scores)]

    assert estimate_onset(ws([0.1, 0.1, 0.1, 1.2, 1.3]), 1.0) == 64.0
    assert estimate_onset(ws([0.1, 0.1, 0.1, 0.2, 0.6, 0.9, 1.2, 1.3]), 1.0) == 80.0
    # a gap ends the run: never before the first window after it
    w = ws([0.1, 0.1, 0.1, 0.9, 0.9, 1.2, 1.3])
    w[4:] = [x._replace(start=x.start + 100, end=x.end + 100) for x in w[4:]]
    assert estimate_onset(w, 1.0) == w[4].end
    assert estimate_onset([], 1.0) is None


def test_a_raise_not_diagnosed_in_time_says_diagnosis_coming_then_is_updated(cfg):
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        tr = _run(mon, store, _plant(), 6, diagnose=False)
        (up,) = [t for t in tr if t.to_state.value == "unacknowledged"]
        (a,) = store.alarms()
        assert up.condition == "diagnosis coming" and a["cause"] == "diagnosis coming"
        assert mon.diagnosis_text == "diagnosis coming"
        h = store.history("V001")
        assert set(h[h["faulty"]]["diagnosis"]) == {"diagnosis coming"}
        assert mon.undiagnosed()  # queued, not dropped
        n = mon.diagnose_pending()
        mon.commit(store)
        assert n == int(h["faulty"].sum()) and not mon.undiagnosed()
        (a,) = store.alarms()
        j = store.journal("V001")
        h = store.history("V001")
    assert a["cause"].startswith("friction rose from 5.0 %")
    assert a["diagnosis"].startswith("friction rose from 5.0 %")
    assert a["action"] == "check the packing, lubricate the stem"
    assert a["state"] == "unacknowledged" and a["detail"] == up.cause
    assert mon.diagnosis_text == a["diagnosis"]
    late = [e for e in j if e.event == "diagnosed"]
    assert len(late) == 1 and late[0].from_state == late[0].to_state == "unacknowledged"
    assert late[0].window_seq == int(
        h[h["end_time"].map(lambda x: x.timestamp()) == up.time]["seq"].iloc[0]
    )
    others = [e for e in j if e.event == "window_diagnosed"]
    assert len(others) == int(h["faulty"].sum()) - 1
    # the history reads every faulty window with its late diagnosis
    assert set(h[h["faulty"]]["diagnosis_fault"]) == {"friction"}
    np.testing.assert_allclose(h[h["faulty"]]["diagnosis_size"], 10.0, atol=0.5)


def test_beyond_the_queue_bound_the_oldest_non_raise_windows_are_given_up(cfg, monkeypatch):
    monkeypatch.setattr(monitor_module, "MAX_QUEUED", 2)
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        _run(mon, store, _plant(), 10, diagnose=False)
        mon.commit(store)  # the last windows given up are journaled with the next commit
        j = store.journal("V001")
        h = store.history("V001")
    given_up = [e for e in j if e.event == "diagnosis_given_up"]
    n_bad = int(h["faulty"].sum())
    assert n_bad > 3 and len(given_up) == n_bad - 2
    assert all("more than 2 faulty windows waited" in e.cause for e in given_up)
    queued = mon._queued
    assert len(queued) == 2 and any(raised for _pw, _seq, raised in queued)


def test_the_queue_takes_a_slow_diagnosis_at_a_later_flush_the_raise_first(cfg):
    mon = ValveMonitor(cfg.valves[0])
    gate = threading.Event()
    real = mon.diagnose
    order = []

    def slow(pw):
        gate.wait(10)
        order.append(pw.end_time)
        return real(pw)

    mon.diagnose = slow

    async def scenario(store):
        pool = concurrent.futures.ThreadPoolExecutor(1)
        q = DiagnosisQueue(pool, limit=20)
        try:
            sim, k = _plant(), 0
            for _ in range(6):
                k = _add(mon, sim, k)
                assert await q.step([mon], timeout_s=0.05) == 0  # none done in time
                mon.commit(store)
            (a,) = store.alarms()
            assert a["cause"] == "diagnosis coming" and q.running
            gate.set()
            for _ in range(100):
                await q.step([mon], timeout_s=0.5)
                if not mon.undiagnosed():
                    break
            mon.commit(store)
            return store.alarms()[0], q.running
        finally:
            pool.shutdown(wait=True)

    with Store(cfg.store_path, create=True, monitor=True) as store:
        a, running = asyncio.run(scenario(store))
        raise_time = next(e.time for e in store.journal("V001") if e.to_state == "unacknowledged")
    assert running == 0 and a["cause"].startswith("friction rose from 5.0 %")
    # the raising window's diagnosis went to the worker before the later windows'
    later = [t for t in order if t > raise_time]
    assert order.index(raise_time) < order.index(later[0]) if later else True


def test_a_stale_valve_says_signals_lost_with_the_time_and_keeps_the_fault(cfg):
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        _run(mon, store, _plant(), 6)
        mon.commit(store, signal_problem="stale")
        (a,) = store.alarms()
    last = mon.last_time
    hhmm = __import__("datetime").datetime.fromtimestamp(last, tz=__import__("datetime").UTC)
    assert a["cause"].startswith(f"signals lost since {hhmm:%H:%M} UTC; friction rose")
    assert a["action"].startswith("check the transmitter, the gateway")
    assert a["action"].endswith("check the packing, lubricate the stem")
