"""sim-plant: a real asyncua server on 127.0.0.1 read by a real asyncua client."""

from __future__ import annotations

import asyncio
import time

import numpy as np
import pytest

pytest.importorskip("asyncua")

from asyncua import Client, ua

from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.opcua._client import subscribe_every_sample
from valvewatch.live.opcua._simplant import SIM_PLANT_NAMESPACE, SimPlantServer

from .helpers import wait_until

T0 = 1_797_292_800.0


def _plant():
    faults = [PlantFault("V002", "offset", -5.0, 5.0)]
    return PlantSimulator(3, dt=0.1, noise_std=0.001, faults=faults, rng=7)


class Collector:
    def __init__(self):
        self.samples = {}

    def datachange_notification(self, node, val, data):
        dv = data.monitored_item.Value
        self.samples.setdefault(node.nodeid.to_string(), []).append(
            (dv.SourceTimestamp.timestamp(), val, dv.StatusCode.is_good())
        )


async def _session(n_samples, speed):
    srv = SimPlantServer(_plant(), "opc.tcp://127.0.0.1:0", speed=speed, start_time=T0, block=64)
    await srv.start()
    try:
        assert srv.port > 0
        async with Client(srv.endpoint, timeout=10) as client:
            ns = await client.get_namespace_index(SIM_PLANT_NAMESPACE)
            nodes = {}
            for v in ("V001", "V002", "V003"):
                for sig in ("Input", "Position"):
                    node = await client.nodes.objects.get_child(
                        [f"{ns}:Plant", f"{ns}:{v}", f"{ns}:{sig}"]
                    )
                    nodes[(v, sig)] = node
            assert nodes[("V001", "Input")].nodeid.to_string() == f"ns={ns};s=Plant/V001/Input"
            handler = Collector()
            sub = await client.create_subscription(50, handler)
            ids = await subscribe_every_sample(
                sub, list(nodes.values()), sampling_interval_ms=0, queue_size=2000
            )
            assert all(isinstance(i, int) for i in ids)
            await wait_until(  # the initial (NaN) value of every node has arrived
                lambda: all(handler.samples.get(n.nodeid.to_string()) for n in nodes.values()),
                "the initial value of every node",
                timeout=30,
            )
            handler.samples.clear()
            t = time.monotonic()
            await srv.run(samples=n_samples)
            elapsed = time.monotonic() - t
            for _ in range(100):  # drain the last publishes
                if all(
                    len(handler.samples.get(n.nodeid.to_string(), [])) >= n_samples
                    for n in nodes.values()
                ):
                    break
                await asyncio.sleep(0.05)
            await sub.delete()
        return ns, nodes, handler.samples, elapsed
    finally:
        await srv.stop()


@pytest.mark.slow
def test_sim_plant_publishes_the_simulator_over_opc_ua():
    n = 150
    _, nodes, got, elapsed = asyncio.run(asyncio.wait_for(_session(n, speed=10.0), 60))
    # source time stamps advance by dt per sample whatever the speed
    ref = _plant()
    blocks = [ref.next_block(64) for _ in range(2)] + [ref.next_block(n - 128)]
    p = np.concatenate([b.pressure_kpa for b in blocks], axis=1)
    y = np.concatenate([b.position_pct for b in blocks], axis=1)
    for i, v in enumerate(("V001", "V002", "V003")):
        for sig, want in (("Input", p[i]), ("Position", y[i])):
            rows = got[nodes[(v, sig)].nodeid.to_string()]
            ts = np.array([r[0] for r in rows])
            vals = np.array([r[1] for r in rows])
            assert len(rows) == n, (v, sig)
            np.testing.assert_allclose(ts - T0, 0.1 * np.arange(n), atol=1e-6)
            np.testing.assert_allclose(vals, want, rtol=0, atol=1e-12)
            assert all(r[2] for r in rows)
    assert p.min() >= 20 and p.max() <= 100 and y.min() > -1 and y.max() < 101
    # the wall-clock pace is dt / speed per sample: 15 s of plant in about 1.5 s
    assert 1.3 < elapsed < 6.0


def test_sim_plant_bad_endpoint():
    from valvewatch import ParameterError

    with pytest.raises(ParameterError, match=r"opc\.tcp://HOST:PORT"):
        SimPlantServer(_plant(), "http://127.0.0.1:4840")
    with pytest.raises(ParameterError, match="'speed'"):
        SimPlantServer(_plant(), "opc.tcp://127.0.0.1:0", speed=0)
    _ = ua  # asyncua is the real thing here


# --- the command line -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--fault", "V009:friction:0.1:1"], "fault on valve 'V009'"),
        (["--fault", "V001:spring:0.1:1"], "unknown fault kind"),
        (["--fault", "V001:friction:0.1"], "VALVE:KIND:SIZE:START_S"),
        (["--endpoint", "127.0.0.1:4840"], "opc.tcp://HOST:PORT"),
        (["--speed", "0"], "--speed"),
    ],
)
def test_cli_errors_are_one_line(capsys, extra, message):
    from valvewatch.cli import main

    argv = ["sim-plant", "--endpoint", "opc.tcp://127.0.0.1:0", "--valves", "2", *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and message in err


@pytest.mark.slow
def test_cli_runs_for_a_duration(capsys):
    from valvewatch.cli import main

    argv = ["sim-plant", "--endpoint", "opc.tcp://127.0.0.1:0", "--valves", "2", "--duration"]
    assert main([*argv, "3", "--speed", "30", "--dt", "0.1"]) == 0
    err = capsys.readouterr().err
    assert "2 valves (V001..V002) at opc.tcp://127.0.0.1:" in err and "sample 0 at 20" in err
    assert "published 30 samples per valve" in err


@pytest.mark.slow
def test_cli_serves_until_sigterm(tmp_path):
    import os
    import re
    import signal
    import subprocess
    import sys
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "src"
    code = "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["sim-plant", "--endpoint", "opc.tcp://127.0.0.1:0", "--valves", "2", "--speed", "5"]
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *argv, "--fault", "V002:offset:-5:0"],
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(src)},
    )
    try:
        line = ""
        deadline = time.monotonic() + 60
        while "at opc.tcp://" not in line and time.monotonic() < deadline:
            line = proc.stderr.readline()
        url = re.search(r"(opc\.tcp://127\.0\.0\.1:\d+)", line).group(1)

        async def read():
            async with Client(url, timeout=10) as c:
                ns = await c.get_namespace_index(SIM_PLANT_NAMESPACE)
                node = c.get_node(f"ns={ns};s=Plant/V002/Position")
                await asyncio.sleep(0.5)
                dv = await node.read_data_value()
                return dv.Value.Value, dv.SourceTimestamp

        value, ts = asyncio.run(asyncio.wait_for(read(), 30))
        assert 0 <= value <= 100 and ts is not None
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 0
        assert "stopped" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
