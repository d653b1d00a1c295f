"""The monitor's own OPC UA server over real asyncua on 127.0.0.1 (bounded in time)."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import datetime

import pytest

pytest.importorskip("asyncua")

from asyncua import Client, ua

from valvewatch.live import AlarmState, Store
from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.config._config import load_config
from valvewatch.live.opcua._server import MONITOR_NAMESPACE, status_node_id
from valvewatch.live.opcua._service import MonitorService
from valvewatch.live.opcua._simplant import SimPlantServer

from .helpers import wait_until
from .test_service import VALVE

CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"

[store]
path = "store"
flush_s = 0.2

[server]
endpoint = "opc.tcp://127.0.0.1:0"

[[server.user]]
name = "ana"
role = "operator"
password = "an operator's own passphrase"

[alarm]
on_count = 2
on_window = 3
{valves}
"""


async def _scenario(tmp_path):
    faults = [PlantFault("V002", "offset", -8.0, 20.0)]
    sim = PlantSimulator(2, dt=0.1, noise_std=0.002, faults=faults, rng=7)
    plant = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=20.0, duration_s=200.0)
    await plant.start()
    # no sample before the first read: not stale meanwhile, however long the start takes
    valves = "".join(VALVE.format(name=n) + "stale_after_s = 600.0\n" for n in sim.names)
    (tmp_path / "monitor.toml").write_text(CONFIG.format(endpoint=plant.endpoint, valves=valves))
    published = []
    service = MonitorService(
        load_config(tmp_path / "monitor.toml"),
        on_published=lambda v, st, t: published.append((v, int(st.status))),
    )
    task = asyncio.ensure_future(service.run(handle_signals=False))
    feed = None
    seen = {}
    try:

        def ready():
            return service.connected and service.server is not None and service.server.port > 0

        await wait_until(ready, "the monitor to subscribe and serve")
        operator = Client(service.server.endpoint, timeout=10)
        operator.set_user("ana")
        operator.set_password("an operator's own passphrase")
        async with operator as client:
            ns = await client.get_namespace_index(MONITOR_NAMESPACE)
            # browse path and node id name the same node
            health = await client.nodes.objects.get_child(
                [f"{ns}:valvewatch", f"{ns}:V002", f"{ns}:DeviceHealth"]
            )
            assert health.nodeid.to_string() == status_node_id(ns, "V002", "DeviceHealth")
            assert await health.read_data_type_as_variant_type() == ua.VariantType.Int32
            node = {
                (v, n): client.get_node(status_node_id(ns, v, n))
                for v in ("V001", "V002")
                for n in ("DeviceHealth", "AlarmState", "Score", "Threshold", "LastWindowEnd")
            }
            # before the plant sends its first sample: connected, no window judged yet
            reasons = client.get_node(status_node_id(ns, "V002", "StatusReasons"))

            async def nothing_judged():
                return await reasons.read_value() == "no window judged yet"

            await wait_until(nothing_judged, "V002's status once connected")
            seen["before"] = await node["V002", "DeviceHealth"].read_value()
            feed = asyncio.ensure_future(plant.run(duration_s=200.0))

            async def maintenance():
                return await node["V002", "DeviceHealth"].read_value() == 4

            await wait_until(maintenance, "V002's DeviceHealth to become 4", timeout=90.0)
            seen["alarm"] = await node["V002", "AlarmState"].read_value()
            seen["score"] = await node["V002", "Score"].read_value()
            seen["threshold"] = await node["V002", "Threshold"].read_value()
            seen["end"] = await node["V002", "LastWindowEnd"].read_value()
            seen["v1"] = await node["V001", "DeviceHealth"].read_value()
            seen["v1_alarm"] = await node["V001", "AlarmState"].read_value()
            obj = client.get_node(f"ns={ns};s=valvewatch/V002")
            with pytest.raises(ua.UaStatusCodeError) as bad:
                await obj.call_method(f"{ns}:Shelve", ua.Variant(-1.0, ua.VariantType.Double))
            seen["bad_shelve"] = bad.value.code
            seen["ack"] = await obj.call_method(f"{ns}:Acknowledge")
            with Store(service.cfg.store_path) as s:  # a second reader, as the CLI is
                seen["stored"] = s.state("V002").alarm.state
                seen["journal"] = [(e.to_state, e.by) for e in s.journal("V002")]
            seen["alarm_after"] = await node["V002", "AlarmState"].read_value()
            seen["shelve"] = await obj.call_method(
                f"{ns}:Shelve", ua.Variant(600.0, ua.VariantType.Double)
            )
            seen["health_shelved"] = await node["V002", "DeviceHealth"].read_value()
    finally:
        if feed is not None:
            feed.cancel()  # on a loaded machine the 200 s may have been fed already
            with contextlib.suppress(asyncio.CancelledError):
                await feed
        service.stop()
        await asyncio.wait_for(task, 20)
        await plant.stop()
    return service, seen, published


@pytest.mark.slow
def test_the_monitor_serves_device_health_and_takes_an_acknowledge(tmp_path, model_file):
    service, seen, published = asyncio.run(asyncio.wait_for(_scenario(tmp_path), 150))
    # no window judged yet: function check; then the confirmed fault: maintenance required
    assert seen["before"] == 2
    assert seen["alarm"] == "unacknowledged"
    assert seen["score"] > seen["threshold"] > 0
    assert seen["end"].year >= 2024
    assert seen["v1"] == 0 and seen["v1_alarm"] == "normal"
    assert seen["bad_shelve"] == ua.StatusCodes.BadInvalidArgument
    # Acknowledge went through the store's journal, as `valvewatch alarms ack` does
    assert seen["ack"] == "acknowledged"
    assert seen["stored"] is AlarmState.ACKNOWLEDGED
    assert (AlarmState.ACKNOWLEDGED.value, "ana (OPC UA)") in seen["journal"]
    assert seen["alarm_after"] == "acknowledged"
    assert seen["shelve"] == "shelved" and seen["health_shelved"] == 2
    # the published health went 2 (nothing judged) -> 0 ... -> 4 on V002
    v2 = [c for v, c in published if v == "V002"]
    assert v2[0] == 2 and 4 in v2
    with Store(service.cfg.store_path) as s:
        assert s.state("V002").alarm.state is AlarmState.SHELVED
        causes = [e.cause for e in s.journal("V002") if e.by == "ana (OPC UA)"]
        assert causes == ["acknowledged", "shelved for 10 min"]


def test_a_bad_server_endpoint_is_a_config_error(tmp_path, model_file):
    from valvewatch.live import ConfigError

    text = CONFIG.format(endpoint="opc.tcp://127.0.0.1:4840", valves=VALVE.format(name="V001"))
    (tmp_path / "m.toml").write_text(text.replace("127.0.0.1:0", "localhost"))
    with pytest.raises(ConfigError, match=r"\[server\].*opc.tcp://HOST:PORT"):
        load_config(tmp_path / "m.toml")


@pytest.mark.slow
def test_a_publish_writes_only_the_variables_that_changed():
    from valvewatch.live._status import NE107
    from valvewatch.live.opcua._server import MonitorServer, PublishedStatus

    async def no_action(valve, action, duration, by):  # pragma: no cover - not called
        raise AssertionError

    async def run():
        server = MonitorServer("opc.tcp://127.0.0.1:0", ["V001"], on_action=no_action)
        await server.start()
        try:
            first = PublishedStatus(
                status=NE107.NORMAL,
                reasons=("good",),
                alarm_state="normal",
                score=0.5,
                threshold=1.0,
                residual_rms_pct=0.2,
                last_window_end=1_797_292_816.0,
                diagnosis="",
            )
            await server.publish("V001", first)
            async with Client(server.endpoint, timeout=10) as client:
                ns = await client.get_namespace_index(MONITOR_NAMESPACE)

                async def read():
                    out = {}
                    for name in ("DeviceHealth", "Score", "Threshold", "LastWindowEnd"):
                        node = client.get_node(status_node_id(ns, "V001", name))
                        dv = await node.read_data_value()
                        out[name] = (dv.Value.Value, dv.SourceTimestamp)
                    return out

                before = await read()
                stamp = before["Score"][1]
                # what is written next is stamped later: wait for the clock to pass it
                await wait_until(lambda: ua.DateTime.now(datetime.UTC) > stamp, "the clock")
                second = dataclasses.replace(first, score=0.7, last_window_end=1_797_292_832.0)
                await server.publish("V001", second)
                after = await read()
                assert after["Score"][0] == 0.7 and after["Score"][1] > before["Score"][1]
                assert after["LastWindowEnd"][1] == after["Score"][1]  # one time stamp
                # unchanged: neither written again nor re-stamped
                assert after["DeviceHealth"] == before["DeviceHealth"]
                assert after["Threshold"] == before["Threshold"]
                await server.publish("V001", second, force=True)
                forced = await read()
                assert forced["Threshold"][1] > after["Threshold"][1]
        finally:
            await asyncio.wait_for(server.stop(), 10)

    asyncio.run(asyncio.wait_for(run(), 60))
