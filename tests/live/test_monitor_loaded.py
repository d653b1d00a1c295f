"""The monitor on a loaded machine: every alarm carries a diagnosis in words within two
windows of its raise (sim-plant and the monitor over OPC UA on 127.0.0.1, a busy process
on the other core, the webhook to a local HTTP server; everything stopped by the test).

``pytest -m slow tests/live/test_monitor_loaded.py -s`` prints the figures quoted in
docs/monitoring.md ("Diagnosis on a loaded machine").
"""

from __future__ import annotations

import asyncio
import copy
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from valvewatch.detection import detector_config
from valvewatch.diagnosis import identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.live import Store
from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.config._config import load_config
from valvewatch.model import ValveModel
from valvewatch.valve import simulate

WINDOW_S = 16.0
SPEED = 10.0
PLANT_S = 240.0

CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"
[store]
path = "store"
flush_s = 0.3
[alarm]
on_count = 2
on_window = 3
webhook = "{webhook}"
webhook_timeout_s = 2
"""
VALVE = """
[[valve]]
name = "{name}"
model = "p.json"
input = "Plant/{name}/Input"
position = "ns=2;s=Plant/{name}/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
"""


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


class Hook:
    """An HTTP endpoint on 127.0.0.1 that keeps every JSON body POSTed to it."""

    def __init__(self) -> None:
        self.bodies: list[dict] = []

    async def handle(self, reader, writer):
        head = await reader.readuntil(b"\r\n\r\n")
        n = next(
            int(x.split(b":")[1])
            for x in head.split(b"\r\n")
            if x.lower().startswith(b"content-length")
        )
        self.bodies.append(json.loads(await reader.readexactly(n)))
        writer.write(b"HTTP/1.1 204 No Content\r\nContent-Length: 0\r\n\r\n")
        await writer.drain()
        writer.close()


def _busy() -> subprocess.Popen:
    """A process that keeps one core busy (the other one is the monitor's)."""
    return subprocess.Popen([sys.executable, "-c", "while 1: pass"])


async def _live_run(tmp_path):
    """sim-plant, the monitor (with its webhook) and an HTTP endpoint, all on 127.0.0.1;
    returns the service, the endpoint, the CPU time, the load and the plant's start, and
    what the monitor showed as V002's diagnosis, polled every 0.1 s."""
    from valvewatch.live.opcua._service import MonitorService
    from valvewatch.live.opcua._simplant import SimPlantServer

    faults = [PlantFault("V002", "friction", 0.10, 40.0)]
    sim = PlantSimulator(3, dt=0.1, noise_std=0.002, faults=faults, rng=7)
    plant = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=SPEED, duration_s=PLANT_S)
    hook = Hook()
    http = await asyncio.start_server(hook.handle, "127.0.0.1", 0)
    url = f"http://127.0.0.1:{http.sockets[0].getsockname()[1]}/alarms"
    await plant.start()
    text = CONFIG.format(endpoint=plant.endpoint, webhook=url)
    text += "".join(VALVE.format(name=n) for n in sim.names)
    (tmp_path / "m.toml").write_text(text)
    service = MonitorService(load_config(tmp_path / "m.toml"))
    task = asyncio.ensure_future(service.run(handle_signals=False))
    feed = None
    try:
        loop = asyncio.get_running_loop()
        end = loop.time() + 60
        while not service.connected:
            assert loop.time() < end, "the monitor did not connect"
            await asyncio.sleep(0.05)
        c0 = time.process_time()
        feed = asyncio.ensure_future(plant.run(duration_s=PLANT_S))
        shown: list[str] = []
        while not feed.done():
            assert loop.time() < end + PLANT_S / SPEED + 60, "the plant did not finish"
            text = service.published_status("V002").diagnosis
            if not shown or shown[-1] != text:
                shown.append(text)
            await asyncio.sleep(0.1)
        await asyncio.sleep(3.0)  # the last windows judged, diagnosed and committed
        cpu = time.process_time() - c0
        return service, hook, cpu, os.getloadavg()[0], plant.start_time, shown
    finally:
        if feed is not None and not feed.done():
            feed.cancel()
            with pytest.raises(asyncio.CancelledError):
                await feed
        service.stop()
        await asyncio.wait_for(task, 30)
        await plant.stop()
        http.close()


@pytest.mark.slow
def test_every_alarm_is_diagnosed_within_two_windows_on_a_loaded_machine(tmp_path, physical_model):
    pytest.importorskip("asyncua")
    physical_model.save(tmp_path / "p.json")
    busy = [_busy()]
    try:
        service, hook, cpu, load, t0, _shown = asyncio.run(
            asyncio.wait_for(_live_run(tmp_path), 240)
        )
    finally:
        for p in busy:
            p.kill()
            p.wait(10)
    with Store(service.cfg.store_path) as s:
        journal = s.journal()
        alarms = {a["valve"]: a for a in s.alarms()}
        history = s.history()
    raises = [e for e in journal if e.event == "window" and e.to_state == "unacknowledged"]
    assert [e.valve for e in raises] == ["V002"]  # the healthy valves raise none
    lags = []
    for r in raises:
        if r.condition and r.condition != "diagnosis coming":
            lags.append(0.0)
            continue
        late = [e for e in journal if e.event == "diagnosed" and e.valve == r.valve and e.id > r.id]
        assert late, f"the raise of {r.valve} was never diagnosed"
        lags.append((late[0].time - r.time) / WINDOW_S)
    a = alarms["V002"]
    assert a["cause"].startswith("friction rose from 5.0 % to about")
    assert a["action"] == "check the packing, lubricate the stem"
    assert max(lags) <= 2.0, lags
    onset = a["onset"]
    onset_s = raises[0].onset - t0  # plant time; the friction began at 40 s
    assert 40.0 <= onset_s <= 40.0 + 2 * WINDOW_S, onset_s
    # the webhook had the raise (and the diagnosis, if it came later)
    events = [(b["event"], b["valve"]) for b in hook.bodies]
    assert ("raised", "V002") in events
    assert any(b["cause"].startswith("friction rose") for b in hook.bodies)
    bad = history[history["faulty"]]
    gone = [e for e in journal if e.event in ("diagnosis_given_up", "webhook_failed")]
    undiagnosed = int(bad["diagnosis_fault"].isna().sum())
    print(
        f"\nloaded live run: speed {SPEED:g}, {PLANT_S:g} s of plant time, 3 valves, a busy "
        f"process on the other core (load average {load:.2f}); monitor process CPU "
        f"{cpu:.1f} s; raises {len(raises)}; raise-to-diagnosis lag in windows {lags}; "
        f"faulty windows {len(bad)}, without a diagnosis {undiagnosed}; given up or failed "
        f"{len(gone)}; webhook notifications {events}; onset {onset} ({onset_s:.1f} s of "
        f"plant time; the fault began at 40 s), raised {a['raised_at']}"
    )
    assert undiagnosed == 0 and not gone


@pytest.mark.slow
def test_a_raise_diagnosed_late_says_diagnosis_coming_then_is_updated(
    tmp_path, physical_model, monkeypatch
):
    """The first diagnoses slower than the flush's wait (3 s against 2 s): the raise is
    committed as "diagnosis coming", shown so, then updated in the store, the status and
    the webhook."""
    pytest.importorskip("asyncua")
    from valvewatch.live import ValveMonitor

    physical_model.save(tmp_path / "p.json")
    real = ValveMonitor.diagnose
    calls = []

    def slow(self, pw):  # in the worker thread: the event loop goes on
        calls.append(pw)
        if len(calls) <= 3:  # the first faulty windows' (the raise's among them)
            time.sleep(3.0)
        return real(self, pw)

    monkeypatch.setattr(ValveMonitor, "diagnose", slow)
    service, hook, _cpu, _load, _t0, shown = asyncio.run(asyncio.wait_for(_live_run(tmp_path), 240))
    with Store(service.cfg.store_path) as s:
        journal = s.journal("V002")
        a = s.alarms()[0]
    (up,) = [e for e in journal if e.event == "window" and e.to_state == "unacknowledged"]
    assert up.condition == "diagnosis coming"
    late = [e for e in journal if e.event == "diagnosed"]
    assert len(late) == 1 and late[0].id > up.id and late[0].window_seq is not None
    assert a["cause"].startswith("friction rose from 5.0 % to about")
    assert "diagnosis coming" in shown
    assert shown[-1].startswith("friction rose from 5.0 % to about")
    assert shown.index("diagnosis coming") < len(shown) - 1
    events = [b["event"] for b in hook.bodies if b["valve"] == "V002"]
    assert events[:2] == ["raised", "diagnosed"]
    assert hook.bodies[0]["cause"] == "diagnosis coming"
    assert hook.bodies[1]["cause"].startswith("friction rose from 5.0 %")
