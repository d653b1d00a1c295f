"""A frozen (stale) value: NE 107 Failure with the cause 'stale', and recovery when it moves."""

from __future__ import annotations

import asyncio
import math

import numpy as np
import pytest

from valvewatch.excitation import band_limited_uniform
from valvewatch.live import NE107, Store
from valvewatch.valve import simulate

from .test_monitor_core import T0, _cfg

DT = 0.1


def _record(n, seed=4):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    return T0 + np.arange(n) * DT, 20 + 80 * u, y


def _feed(mon, store, t, p, y, k0, k1, chunk=50):
    """Feed samples k0..k1 in chunks, committing after each as the service does."""
    statuses = []
    for a in range(k0, k1, chunk):
        for k in range(a, min(a + chunk, k1)):
            assert mon.add("input", t[k], p[k])
            assert mon.add("position", t[k], y[k])
        mon.process()
        mon.commit(store, signal_problem="stale" if mon.frozen else None, force=True)
        statuses.append((min(a + chunk, k1), mon.status, mon.reasons, mon.frozen))
    return statuses


def test_a_frozen_position_is_stale_until_it_moves_again(tmp_path, small_model):
    from valvewatch.live.monitor._monitor import ValveMonitor

    model, rule = small_model
    t, p, y = _record(4000)
    f0, f1 = 1000, 1800  # the transmitter serves y[f0] from sample f0 to f1 (80 s)
    y = y.copy()
    y[f0:f1] = y[f0]
    mon = ValveMonitor(_cfg(model, rule, frozen_after_s=20.0))
    with Store(tmp_path / "s", create=True, monitor=True) as store:
        st = _feed(mon, store, t, p, y, 0, 4000)
        journal = store.journal("V001")
        h = store.history("V001")
        final = store.state("V001")
    limit = f0 + round(20.0 / DT)  # 20 s after the value froze
    by_k = {k: (s, r, fr) for k, s, r, fr in st}
    # before the limit: judged as usual; past it: Failure, signals stale
    assert by_k[1200] == (by_k[1200][0], by_k[1200][1], ())
    assert by_k[1200][0] is not NE107.FAILURE
    for k in range(1250, f1, 50):
        s, r, fr = by_k[k]
        assert fr == ("position",) and s is NE107.FAILURE and r[0] == "signals stale", k
    # it moves again: no longer stale, and judged again after the gap
    assert by_k[f1 + 50][2] == ()
    assert by_k[4000][0] is not NE107.FAILURE and final.status is not NE107.FAILURE
    events = [(e.event, e.time) for e in journal if e.event in ("stale", "fresh", "gap")]
    assert [e for e, _ in events] == ["stale", "gap", "fresh"]  # by time
    when = dict(events)
    # journaled at the first repeat more than 20 s after the value froze
    assert t[limit] - 1e-6 <= when["stale"] <= t[limit + 1] + 1e-6
    assert when["fresh"] == pytest.approx(t[f1], abs=1e-6)
    stale = next(e for e in journal if e.event == "stale")
    assert "position frozen" in stale.cause and f"{y[f0]:.6g}" in stale.cause
    # no window is judged on the dropped repeats: every window ends before the limit
    # was passed or starts after the value moved again
    starts = h["start_time"].map(lambda x: x.timestamp()).to_numpy()
    ends = h["end_time"].map(lambda x: x.timestamp()).to_numpy()
    assert np.all((ends <= t[limit] + 1e-6) | (starts >= t[f1] - 1e-6))
    assert np.any(starts >= t[f1] - 1e-6) and np.any(ends <= t[limit])


def test_a_held_input_is_not_stale_by_default_and_a_moving_value_never(tmp_path, small_model):
    from valvewatch.live.monitor._monitor import ValveMonitor

    model, rule = small_model
    t, p, y = _record(2000)
    p = p.copy()
    p[200:1800] = p[200]  # a controller in manual for 160 s
    mon = ValveMonitor(_cfg(model, rule, frozen_after_s=20.0))
    assert math.isinf(mon.cfg.input_frozen_after_s)
    with Store(tmp_path / "s", create=True, monitor=True) as store:
        st = _feed(mon, store, t, p, y, 0, 2000)
        assert not [e for e in store.journal("V001") if e.event == "stale"]
    assert all(fr == () for *_, fr in st)
    # with a limit for the input too, the same held input is stale
    mon = ValveMonitor(_cfg(model, rule, frozen_after_s=20.0, input_frozen_after_s=30.0))
    with Store(tmp_path / "s2", create=True, monitor=True) as store:
        st = _feed(mon, store, t, p, y, 0, 2000)
    assert ("input",) in [fr for *_, fr in st]


def test_a_repeated_source_time_stamp_is_not_a_new_sample(small_model):
    from valvewatch.live.monitor._monitor import ValveMonitor

    model, rule = small_model
    mon = ValveMonitor(_cfg(model, rule))
    assert mon.add("position", T0, 0.5)
    # a gateway that keeps sending its last sample: not new (the service then goes
    # stale after stale_after_s of wall clock)
    assert not mon.add("position", T0, 0.5)
    assert not mon.add("position", T0, 0.6)
    assert mon.add("position", T0 + DT, 0.6)


@pytest.mark.slow
def test_the_service_reports_a_frozen_position_over_opc_ua(tmp_path, model_file):
    pytest.importorskip("asyncua")
    from valvewatch.live._plant import PlantSimulator
    from valvewatch.live.config._config import load_config
    from valvewatch.live.opcua._service import MonitorService
    from valvewatch.live.opcua._simplant import SimPlantServer

    from .helpers import all_arrived, wait_until
    from .test_service import CONFIG, VALVE

    async def scenario():
        sim = PlantSimulator(2, dt=DT, noise_std=0.002, rng=2)
        plant = SimPlantServer(
            sim,
            "opc.tcp://127.0.0.1:0",
            speed=20.0,
            duration_s=100.0,
            freeze=[("V001", "Position", 20.0, 40.0)],
        )
        await plant.start()
        valves = "".join(VALVE.format(name=n) + "frozen_after_s = 10.0\n" for n in sim.names)
        (tmp_path / "m.toml").write_text(CONFIG.format(endpoint=plant.endpoint, valves=valves))
        service = MonitorService(load_config(tmp_path / "m.toml"))
        task = asyncio.ensure_future(service.run(handle_signals=False))
        seen = {"V001": set(), "V002": set()}
        try:
            for _ in range(400):
                if service.connected:
                    break
                await asyncio.sleep(0.05)
            feed = asyncio.ensure_future(plant.run(duration_s=100.0))
            while not feed.done():
                for v in seen:
                    seen[v].add((service.monitors[v].status, service.monitors[v].reasons[:1]))
                await asyncio.sleep(0.05)
            await feed
            last = plant.source_time(plant.samples_published - 1)
            await wait_until(all_arrived(service, last), "the last samples")
        finally:
            service.stop()
            await asyncio.wait_for(task, 20)
            await plant.stop()
        return service, seen

    service, seen = asyncio.run(asyncio.wait_for(scenario(), 120))
    assert (NE107.FAILURE, ("signals stale",)) in seen["V001"]
    assert not any(s is NE107.FAILURE for s, _ in seen["V002"])
    with Store(service.cfg.store_path) as s:
        events = [e.event for e in s.journal("V001")]
        assert "stale" in events and "fresh" in events
        assert events.index("stale") < events.index("fresh")
        assert "stale" not in [e.event for e in s.journal("V002")]
        assert s.state("V001").status is not NE107.FAILURE  # it moved again
