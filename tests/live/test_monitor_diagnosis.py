"""The monitor's diagnosis, position trace and alarm priority: stored, read, published."""

from __future__ import annotations

import asyncio
import copy
import json
import os
import sqlite3

import numpy as np
import pytest

from valvewatch.cli import main
from valvewatch.detection import detector_config
from valvewatch.diagnosis import identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.live import ConfigError, Store, ValveMonitor
from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.config._config import load_config
from valvewatch.model import ValveModel
from valvewatch.valve import simulate

CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"

[store]
path = "store"
flush_s = 0.3
{server}
[alarm]
on_count = 2
on_window = 3
{valves}
"""

VALVE = """
[[valve]]
name = "{name}"
model = "{model}"
input = "Plant/{name}/Input"
position = "ns=2;s=Plant/{name}/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
{extra}
"""

T0 = 1.8e9  # source time of the first sample
FAULT_S = 40.0


@pytest.fixture(scope="module")
def physical_model(small_model):
    """The small model with the healthy valve's physical fit, as ``train`` stores it."""
    g = np.random.default_rng(0)  # the record the small model was trained on
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m, rule = small_model
    return ValveModel(
        copy.deepcopy(m),
        detector=detector_config(rule, window=160, dt=0.1),
        physical_fit=identify_valve(u, y, 0.1, rng=0).to_dict(),
    )


def _config(tmp_path, valves, server="", endpoint="opc.tcp://127.0.0.1:4840"):
    text = "".join(VALVE.format(name=n, model=mp, extra=x) for n, mp, x in valves)
    path = tmp_path / "monitor.toml"
    path.write_text(CONFIG.format(endpoint=endpoint, server=server, valves=text))
    return load_config(path)


def _feed(mon, store, sim, blocks, diagnose=True):
    """Run ``blocks`` blocks of 200 samples of valve 0 through ``mon``, committing each."""
    out = []
    k = 0
    for _ in range(blocks):
        b = sim.next_block(200)
        for j in range(200):
            t = T0 + (k + j) * sim.dt
            mon.add("input", t, float(b.pressure_kpa[0, j]))
            mon.add("position", t, float(b.position_pct[0, j]))
        k += 200
        mon.process()
        if diagnose:
            mon.diagnose_pending()
        out.append((b, *mon.commit(store)))
    return out


def _friction_plant():
    faults = [PlantFault("V001", "friction", 0.10, FAULT_S)]
    return PlantSimulator(1, dt=0.1, noise_std=0.002, faults=faults, rng=11)


def test_a_friction_alarm_carries_its_diagnosis_and_the_window_its_trace(tmp_path, physical_model):
    physical_model.save(tmp_path / "p.json")
    cfg = _config(tmp_path, [("V001", "p.json", 'priority = "high"')])
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        steps = _feed(mon, store, _friction_plant(), 8)
        raises = [t for _b, _r, tr in steps for t in tr if t.to_state.value == "unacknowledged"]
        assert len(raises) == 1
        a = store.alarms()[0]
        h = store.history("V001")
        trace = store.trace("V001")
        journal = store.journal("V001")
    # the alarm names the fault and its size, in words and ranked
    assert a["priority"] == "high"
    assert a["diagnosis"].startswith("friction rose from 5.0 % to about")
    top = a["ranked"][0]
    assert top["fault"] == "friction" and top["unit"] == "% of stroke"
    assert top["size"] == pytest.approx(10.0, abs=0.5)
    lo, hi = top["interval"]
    assert lo <= top["size"] <= hi
    assert raises[0].diagnosis == a["diagnosis"] and raises[0].priority == "high"
    row = next(e for e in journal if e.to_state == "unacknowledged")
    assert row.priority == "high" and row.diagnosis == a["diagnosis"]
    assert json.loads(row.ranked)[0]["fault"] == "friction"
    # every faulty window diagnosed as friction near 10 %; healthy ones carry nothing
    bad = h[h["faulty"]]
    assert len(bad) >= 3 and (bad["end_time"].iloc[0].timestamp() - T0) > FAULT_S
    assert set(bad["diagnosis_fault"]) == {"friction"}
    np.testing.assert_allclose(bad["diagnosis_size"], 10.0, atol=0.5)
    assert h[~h["faulty"]]["diagnosis_fault"].isna().all()
    # the trace: every window's samples, the measured ones exactly those fed
    assert trace.size == 160 * len(h) == 1600
    np.testing.assert_allclose(np.diff(trace.t), 0.1, atol=1e-6)
    fed_y = np.concatenate([b.position_pct[0] for b, _r, _t in steps])
    fed_u = np.concatenate([b.pressure_kpa[0] for b, _r, _t in steps])
    np.testing.assert_allclose(trace.position, fed_y[:1600], rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(trace.input, fed_u[:1600], rtol=1e-6, atol=1e-4)
    # ... and its residual is the one each window was scored with
    rms = np.sqrt(np.mean(trace.residual.astype(float).reshape(-1, 160) ** 2, axis=1))
    np.testing.assert_allclose(rms, h["residual_rms_pct"], rtol=1e-4, atol=1e-5)
    # a span of it
    part = Store(cfg.store_path).trace("V001", since=T0 + 50.0, until=T0 + 60.0)
    assert part.size == 100 and part.t[0] == pytest.approx(T0 + 50.0, abs=1e-6)


def test_a_model_without_a_physical_fit_gives_no_diagnosis_with_the_reason(tmp_path, model_file):
    cfg = _config(tmp_path, [("V001", model_file.name, "")])
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        _feed(mon, store, _friction_plant(), 6)
        a = store.alarms()[0]
        h = store.history("V001")
    assert a["state"] == "unacknowledged" and a["priority"] == "low"  # the default
    assert a["diagnosis"] is None and a["ranked"] is None
    bad = h[h["faulty"]]
    assert len(bad) and bad["diagnosis_fault"].isna().all()
    assert all(
        t.startswith("diagnosis unavailable: the model stores no healthy physical fit")
        for t in bad["diagnosis"]
    )


def test_a_failing_diagnosis_is_reported_and_monitoring_goes_on(
    tmp_path, physical_model, monkeypatch
):
    import valvewatch.diagnosis

    def broken(*args, **kwargs):
        raise RuntimeError("the fit blew up")

    monkeypatch.setattr(valvewatch.diagnosis, "diagnose_record", broken)
    physical_model.save(tmp_path / "p.json")
    cfg = _config(tmp_path, [("V001", "p.json", "")])
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        _feed(mon, store, _friction_plant(), 6)
        h = store.history("V001")
        a = store.alarms()[0]
    assert len(h) == 1200 // 160 and a["state"] == "unacknowledged" and a["diagnosis"] is None
    bad = h[h["faulty"]]
    assert len(bad) and all(
        "diagnosis failed: RuntimeError('the fit blew up')" == t for t in bad["diagnosis"]
    )


def test_the_cli_shows_priority_and_diagnosis(tmp_path, physical_model, capsys):
    physical_model.save(tmp_path / "p.json")
    cfg = _config(tmp_path, [("V001", "p.json", "")])
    mon = ValveMonitor(cfg.valves[0])
    with Store(cfg.store_path, create=True, monitor=True) as store:
        _feed(mon, store, _friction_plant(), 6)
    capsys.readouterr()
    assert main(["alarms", str(cfg.store_path), "--json"]) == 0
    (a,) = json.loads(capsys.readouterr().out)["alarms"]
    assert a["priority"] == "low" and a["ranked"][0]["fault"] == "friction"
    assert main(["alarms", str(cfg.store_path)]) == 0
    out = capsys.readouterr().out
    assert "priority low" in out and "diagnosis: friction rose from 5.0 %" in out
    assert main(["history", str(cfg.store_path), "V001", "--json"]) == 0
    w = json.loads(capsys.readouterr().out)["windows"]
    bad = [r for r in w if r["faulty"]]
    assert bad and all(r["diagnosis_fault"] == "friction" for r in bad)
    assert all(r["diagnosis_unit"] == "% of stroke" for r in bad)
    assert all(r["diagnosis_fault"] is None for r in w if not r["faulty"])
    assert main(["history", str(cfg.store_path), "V001", "--csv"]) == 0
    head = capsys.readouterr().out.splitlines()[0].split(",")
    assert head[-4:] == ["diagnosis_fault", "diagnosis_size", "diagnosis_unit", "diagnosis"]


@pytest.mark.parametrize(
    ("where", "text", "expect"),
    [
        ("valve", 'priority = "urgent"', "priority"),
        ("valve", "priority = 1", "priority"),
        ("alarm", 'priority = "extreme"', "priority"),
    ],
)
def test_a_bad_priority_is_a_one_line_config_error(tmp_path, model_file, where, text, expect):
    body = CONFIG.format(
        endpoint="opc.tcp://127.0.0.1:4840",
        server="",
        valves=VALVE.format(
            name="V001", model=model_file.name, extra=text if where == "valve" else ""
        ),
    )
    if where == "alarm":
        body = body.replace("on_window = 3", "on_window = 3\n" + text)
    (tmp_path / "m.toml").write_text(body)
    with pytest.raises(ConfigError) as e:
        load_config(tmp_path / "m.toml")
    msg = str(e.value)
    assert "\n" not in msg and expect in msg and "'high', 'medium' or 'low'" in msg


def test_priority_from_the_alarm_table_and_the_valve(tmp_path, model_file):
    valves = [("V001", model_file.name, ""), ("V002", model_file.name, 'priority = "medium"')]
    path = tmp_path / "m.toml"
    body = CONFIG.format(
        endpoint="opc.tcp://127.0.0.1:4840",
        server="",
        valves="".join(VALVE.format(name=n, model=mp, extra=x) for n, mp, x in valves),
    )
    path.write_text(body.replace("on_window = 3", 'on_window = 3\npriority = "high"'))
    cfg = load_config(path)
    assert [v.alarm.priority for v in cfg.valves] == ["high", "medium"]


_OLD_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE valve (
    valve TEXT PRIMARY KEY, window_seq INTEGER NOT NULL, last_sample_time REAL,
    detector_state TEXT, alarm_status TEXT NOT NULL, alarm_config TEXT NOT NULL,
    ne107 INTEGER NOT NULL, ne107_reasons TEXT NOT NULL, status_inputs TEXT,
    updated_at REAL NOT NULL);
CREATE TABLE journal (
    id INTEGER PRIMARY KEY AUTOINCREMENT, valve TEXT NOT NULL, time REAL NOT NULL,
    event TEXT NOT NULL, from_state TEXT NOT NULL, to_state TEXT NOT NULL,
    cause TEXT NOT NULL, by TEXT NOT NULL);
INSERT INTO meta VALUES ('schema_version', '1');
INSERT INTO valve VALUES ('V001', 0, NULL, NULL,
    '{"state": "unacknowledged", "active": true, "recent": [true, true], "normal_run": 0,
      "latched": true, "acknowledged": false, "raised_at": 1800000000.0,
      "shelved_until": null, "activations": [1800000000.0], "last_time": 1800000000.0}',
    '{"on_count": 2, "on_window": 3, "off_delay": 3, "latching": true, "chatter_count": 3,
      "chatter_span_s": 600.0, "max_shelve_s": 604800.0}',
    4, '["fault alarm unacknowledged"]', NULL, 0.0);
INSERT INTO journal (valve, time, event, from_state, to_state, cause, by)
    VALUES ('V001', 1800000000.0, 'window', 'normal', 'unacknowledged', 'on-delay', '');
"""


@pytest.mark.parametrize("writable", [True, False])
def test_a_store_written_before_diagnosis_and_traces_reads(tmp_path, writable):
    store = tmp_path / "old"
    store.mkdir()
    con = sqlite3.connect(store / "journal.sqlite")
    con.executescript(_OLD_SCHEMA)
    con.close()
    if not writable:
        if os.geteuid() == 0:
            pytest.skip("root writes to read-only files")
        (store / "journal.sqlite").chmod(0o444)
        store.chmod(0o555)
    try:
        with Store(store) as s:
            (a,) = s.alarms()
            assert a["priority"] == "low" and a["diagnosis"] is None
            (row,) = s.journal("V001")
            assert row.priority is None and row.diagnosis is None
            assert row.to_dict()["ranked"] is None
            assert s.trace("V001").size == 0
            assert s.history("V001").empty
    finally:
        store.chmod(0o755)


@pytest.mark.slow
def test_monitor_publishes_the_diagnosis_over_opc_ua(tmp_path, physical_model):
    pytest.importorskip("asyncua")
    from asyncua import Client

    from valvewatch.live.opcua._server import MONITOR_NAMESPACE, status_node_id
    from valvewatch.live.opcua._service import MonitorService
    from valvewatch.live.opcua._simplant import SimPlantServer

    physical_model.save(tmp_path / "p.json")

    async def scenario():
        faults = [PlantFault("V002", "friction", 0.10, 20.0)]
        sim = PlantSimulator(2, dt=0.1, noise_std=0.002, faults=faults, rng=7)
        plant = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=20.0, duration_s=200.0)
        await plant.start()
        cfg = _config(
            tmp_path,
            [(n, "p.json", "") for n in sim.names],
            server='[server]\nendpoint = "opc.tcp://127.0.0.1:0"\n',
            endpoint=plant.endpoint,
        )
        service = MonitorService(cfg)
        task = asyncio.ensure_future(service.run(handle_signals=False))
        feed = None
        try:
            loop = asyncio.get_running_loop()
            end = loop.time() + 60
            while not (service.connected and service.server and service.server.port > 0):
                assert loop.time() < end, "the monitor did not start"
                await asyncio.sleep(0.05)
            feed = asyncio.ensure_future(plant.run(duration_s=200.0))
            async with Client(service.server.endpoint, timeout=10) as client:
                ns = await client.get_namespace_index(MONITOR_NAMESPACE)
                node = client.get_node(status_node_id(ns, "V002", "Diagnosis"))
                healthy = client.get_node(status_node_id(ns, "V001", "Diagnosis"))
                text = ""
                end = loop.time() + 90
                while not text:
                    assert loop.time() < end, "no diagnosis was published"
                    await asyncio.sleep(0.1)
                    text = await node.read_value()
                return text, await healthy.read_value(), service
        finally:
            if feed is not None:
                feed.cancel()
                with pytest.raises(asyncio.CancelledError):
                    await feed
            service.stop()
            await asyncio.wait_for(task, 20)
            await plant.stop()

    text, healthy, service = asyncio.run(asyncio.wait_for(scenario(), 150))
    assert text.startswith("friction rose from 5.0 % to about") and healthy == ""
    with Store(service.cfg.store_path) as s:
        a = {r["valve"]: r for r in s.alarms()}
    assert set(a) == {"V002"} and a["V002"]["diagnosis"] == text
    assert a["V002"]["ranked"][0]["size"] == pytest.approx(10.0, abs=0.5)
