"""The monitor against sim-plant over real OPC UA on 127.0.0.1 (bounded in time)."""

from __future__ import annotations

import asyncio

import pytest

pytest.importorskip("asyncua")

from valvewatch.live import AlarmState, Store
from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.config._config import load_config
from valvewatch.live.opcua._service import MonitorService
from valvewatch.live.opcua._simplant import SimPlantServer

from .helpers import wait_until

CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"
reconnect_min_s = 0.2
reconnect_max_s = 1.0

[store]
path = "store"
flush_s = 0.5

[alarm]
on_count = 3
on_window = 3
{valves}
"""

VALVE = """
[[valve]]
name = "{name}"
model = "v.json"
input = "Plant/{name}/Input"
position = "ns=2;s=Plant/{name}/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
"""

FAULT_START_S = 40.0


def _faults():
    return [PlantFault("V002", "offset", -8.0, FAULT_START_S)]


async def _run(tmp_path, sim_seconds, speed, restart_plant=False):
    sim = PlantSimulator(3, dt=0.1, noise_std=0.002, faults=_faults(), rng=11)
    srv = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=speed, duration_s=sim_seconds)
    await srv.start()
    valves = "".join(VALVE.format(name=n) for n in sim.names)
    (tmp_path / "monitor.toml").write_text(CONFIG.format(endpoint=srv.endpoint, valves=valves))
    cfg = load_config(tmp_path / "monitor.toml")
    service = MonitorService(cfg)
    task = asyncio.ensure_future(service.run(handle_signals=False))
    try:
        for _ in range(200):  # wait until subscribed
            if service.connected:
                break
            await asyncio.sleep(0.05)
        assert service.connected
        if not restart_plant:
            await srv.run(duration_s=sim_seconds)
        else:
            await srv.run(duration_s=sim_seconds / 2)
            await srv.stop()  # the plant server goes away ...
            for _ in range(100):
                if not service.connected:
                    break
                await asyncio.sleep(0.05)
            assert not service.connected
            await asyncio.sleep(0.5)
            srv2 = SimPlantServer(sim, srv.endpoint, speed=speed, start_time=srv.source_time(0))
            srv2.samples_published = srv.samples_published
            await asyncio.sleep(1.0)  # ... and comes back on the same port, later
            srv2.samples_published += int(2.0 / sim.dt)  # samples lost while it was down
            sim.next_block(int(2.0 / sim.dt))
            await srv2.start()
            srv = srv2
            for _ in range(200):
                if service.connected and service.connects == 2:
                    break
                await asyncio.sleep(0.05)
            assert service.connects == 2
            await srv.run(duration_s=sim_seconds / 2)
        last = srv.source_time(srv.samples_published - 1) - 1e-3
        for _ in range(200):  # the last publishes (bounded wait)
            if all(
                (x.last_t or 0) >= last
                for m in service.monitors.values()
                for x in m._signals.values()
            ):
                break
            await asyncio.sleep(0.05)
        else:
            lag = {n: [last - (x.last_t or 0) for x in m._signals.values()]
                   for n, m in service.monitors.items()}  # fmt: skip
            raise AssertionError(f"the last samples did not arrive: {lag}")
    finally:
        service.stop()
        await asyncio.wait_for(task, 20)
        await srv.stop()
    service.plant_start = srv.start_time
    return cfg, service


@pytest.mark.slow
def test_monitor_raises_the_alarm_on_the_faulty_valve_only(tmp_path, model_file, small_model):
    import numpy as np

    from valvewatch.detection import detect

    cfg, service = asyncio.run(asyncio.wait_for(_run(tmp_path, 160.0, speed=25.0), 120))
    # the same samples, generated again: what `detect` says on them
    ref = PlantSimulator(3, dt=0.1, noise_std=0.002, rng=11, faults=_faults())
    blocks = [ref.next_block(200) for _ in range(8)]
    p = np.concatenate([b.pressure_kpa for b in blocks], axis=1)
    y = np.concatenate([b.position_pct for b in blocks], axis=1)
    model, rule = small_model
    with Store(cfg.store_path) as s:
        h = s.history()
        assert set(h["valve"]) == {"V001", "V002", "V003"}
        for i, v in enumerate(("V001", "V002", "V003")):
            hv = h[h["valve"] == v]
            first = hv["start_time"].iloc[0].timestamp() - service.plant_start
            m = service.monitors[v]
            assert first == pytest.approx(0.0, abs=1e-3), (m.n_bad, m.n_backwards, m._anchor)
            want = detect(model, (p[i] - 20) / 80, y[i] / 100, rule, window=160)
            # every window of the 160 s, numbered once, 16 s long, scored as detect does
            assert hv["seq"].tolist() == list(range(1, want.n_windows + 1)), (
                [(e.event, e.cause) for e in s.journal(v)],
                m.n_bad,
                m.n_backwards,
                m.seq,
                s.state(v).window_seq,
                m.last_time - service.plant_start,
                m.det.n_seen,
                len(m.pending),
            )
            d = (hv["end_time"] - hv["start_time"]).dt.total_seconds()
            assert (d - 16.0).abs().max() < 1e-3
            np.testing.assert_allclose(hv["score"], want.score, rtol=1e-9)
            assert hv["faulty"].tolist() == want.faulty.tolist()
        alarms = {a["valve"]: a for a in s.alarms()}
        assert set(alarms) == {"V002"} and alarms["V002"]["state"] == "unacknowledged"
        t0 = h[h["valve"] == "V002"]["start_time"].iloc[0].timestamp()
        raised = s.state("V002").alarm.raised_at - t0
        # raised within 3 windows of the fault start (at the end of a window)
        assert FAULT_START_S < raised <= FAULT_START_S + 3 * 16.0
        assert s.state("V002").status.name == "MAINTENANCE_REQUIRED"
        assert s.state("V003").alarm.state is AlarmState.NORMAL
        assert s.state("V003").status.name == "NORMAL"


@pytest.mark.slow
def test_monitor_survives_a_plant_restart(tmp_path, model_file):
    cfg, _service = asyncio.run(
        asyncio.wait_for(_run(tmp_path, 100.0, speed=25.0, restart_plant=True), 150)
    )
    with Store(cfg.store_path) as s:
        events = [e.event for e in s.journal("V001")]
        assert "source_lost" in events and "gap" in events
        h = s.history("V001")
        assert h["seq"].tolist() == list(range(1, len(h) + 1))
        assert len(h) >= 3


@pytest.mark.slow
def test_monitor_killed_with_sigkill_resumes_from_the_store(tmp_path, model_file):
    import os
    import signal
    import sys
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "src"
    code = "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"

    async def scenario():
        faults = [PlantFault("V002", "offset", -8.0, 10.0)]
        sim = PlantSimulator(2, dt=0.1, noise_std=0.002, faults=faults, rng=5)
        srv = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=10.0, duration_s=164.0)
        await srv.start()
        valves = "".join(VALVE.format(name=n) for n in sim.names)
        text = CONFIG.format(endpoint=srv.endpoint, valves=valves)
        (tmp_path / "monitor.toml").write_text(text)
        store = tmp_path / "store"

        async def start_monitor():
            p = await asyncio.create_subprocess_exec(
                sys.executable, "-c", code, "monitor", str(tmp_path / "monitor.toml"),
                stdout=asyncio.subprocess.DEVNULL,
                stderr=asyncio.subprocess.PIPE,
                env={**os.environ, "PYTHONPATH": str(src)},
            )  # fmt: skip
            while True:  # until it has subscribed
                line = (await asyncio.wait_for(p.stderr.readline(), 60)).decode()
                assert line, "the monitor ended before subscribing"
                if "subscribed" in line:
                    return p

        procs = []
        try:
            procs.append(await start_monitor())
            await srv.run(duration_s=80.0)  # 5 windows; the alarm raised on V002

            def committed(n):  # the store has V002's alarm and n windows of V001
                def ok():
                    with Store(store) as s:
                        a, b = s.state("V002"), s.state("V001")
                    return (
                        a is not None
                        and a.alarm.state is AlarmState.UNACKNOWLEDGED
                        and b is not None
                        and b.window_seq >= n
                    )

                return ok

            await wait_until(committed(3), "the first monitor's commits")
            procs[0].send_signal(signal.SIGKILL)
            await procs[0].wait()
            with Store(store) as s:
                before = s.state("V002")
                n_before = s.state("V001").window_seq
            assert before.alarm.state is AlarmState.UNACKNOWLEDGED and n_before >= 3
            await srv.run(duration_s=20.0)  # samples while the monitor is down: a gap
            procs.append(await start_monitor())
            await srv.run(duration_s=64.0)
            await wait_until(committed(n_before + 1), "the second monitor's commits")
            procs[1].send_signal(signal.SIGTERM)
            assert await asyncio.wait_for(procs[1].wait(), 30) == 0
        finally:
            for p in procs:
                if p.returncode is None:
                    p.kill()
                    await p.wait()
            await srv.stop()
        return before, n_before

    before, n_before = asyncio.run(asyncio.wait_for(scenario(), 240))
    with Store(tmp_path / "store") as s:
        for v in ("V001", "V002"):
            h = s.history(v)
            # numbered once each, in order, never overlapping, more after the restart
            assert h["seq"].tolist() == list(range(1, len(h) + 1))
            assert len(h) > n_before
            starts = h["start_time"].iloc[1:].reset_index(drop=True)
            assert (starts >= h["end_time"].iloc[:-1].reset_index(drop=True)).all()
            gaps = [e for e in s.journal(v) if e.event == "gap"]
            assert len(gaps) == 1 and "detector restarted" in gaps[0].cause
        after = s.state("V002")
        assert after.alarm.state is AlarmState.UNACKNOWLEDGED
        assert after.alarm.raised_at == before.alarm.raised_at  # the same alarm, intact
        raised = [e for e in s.journal("V002") if e.to_state != e.from_state]
        assert [e.to_state for e in raised] == ["unacknowledged"]  # raised once, not again
