"""Bad samples, a clock step back and a mismatched model, over real OPC UA: reported, survived."""

from __future__ import annotations

import asyncio
import datetime as dt

import pytest

pytest.importorskip("asyncua")

from asyncua import ua

from valvewatch.live import NE107, Store
from valvewatch.live._plant import PlantSimulator
from valvewatch.live.config._config import load_config
from valvewatch.live.opcua._service import MonitorService
from valvewatch.live.opcua._simplant import SimPlantServer

from .helpers import all_arrived, wait_until
from .test_service import CONFIG, VALVE

DT = 0.1
N = 1400
BAD = range(300, 330)  # V001's samples with a Bad status (3 s)
STEP_AT, STEP_S = 700, 20.0  # from sample 700 V001's source clock is 20 s behind


async def _publish(plant: SimPlantServer, sim: PlantSimulator, t0: float) -> None:
    """Write every sample with its source time and status, 20 times faster than real time."""
    srv = plant._server
    assert srv is not None
    blocks = [sim.next_block(200) for _ in range(N // 200)]
    for b in blocks:
        for j in range(b.pressure_kpa.shape[1]):
            k = b.first + j
            for i, (n_in, n_pos) in enumerate(plant._nodes):
                t = t0 + k * DT
                code = ua.StatusCode(ua.UInt32(ua.StatusCodes.Good))
                if i == 0 and k in BAD:
                    code = ua.StatusCode(ua.UInt32(ua.StatusCodes.BadSensorFailure))
                if i == 0 and k >= STEP_AT:
                    t -= STEP_S
                ts = dt.datetime.fromtimestamp(t, tz=dt.UTC)
                for node, v in ((n_in, b.pressure_kpa[i, j]), (n_pos, b.position_pct[i, j])):
                    dv = ua.DataValue(
                        ua.Variant(float(v), ua.VariantType.Double),
                        StatusCode=code,
                        SourceTimestamp=ts,
                        ServerTimestamp=ts,
                    )
                    await srv.write_attribute_value(node, dv)
            await asyncio.sleep(DT / 20)


@pytest.mark.slow
def test_bad_samples_a_clock_step_and_a_mismatched_model_are_reported_not_fatal(
    tmp_path, model_file
):
    async def scenario():
        sim = PlantSimulator(2, dt=DT, noise_std=0.002, rng=4)
        plant = SimPlantServer(sim, "opc.tcp://127.0.0.1:0")
        await plant.start()
        valves = VALVE.format(name="V001") + VALVE.format(name="V002").replace(
            "input_range = [20.0, 100.0]", "input_range = [200.0, 300.0]"
        )  # V002's model was trained on another input range: the input is far outside it
        (tmp_path / "m.toml").write_text(CONFIG.format(endpoint=plant.endpoint, valves=valves))
        service = MonitorService(load_config(tmp_path / "m.toml"))
        task = asyncio.ensure_future(service.run(handle_signals=False))
        try:
            for _ in range(400):
                if service.connected:
                    break
                await asyncio.sleep(0.05)
            assert service.connected
            assert plant.start_time is not None
            # 20 times faster than real time: stamped in the past, never ahead of the clock
            t0 = plant.start_time - N * DT
            await _publish(plant, sim, t0)
            # the last samples in (V001's clock stepped back: its input lags by STEP_S)
            ok = all_arrived(service, t0 + (N - 1) * DT - STEP_S - DT)
            await wait_until(lambda: task.done() or ok(), "the last samples")
            assert not task.done()  # nothing stopped the service
        finally:
            service.stop()
            await asyncio.wait_for(task, 30)
            await plant.stop()
        return service

    service = asyncio.run(asyncio.wait_for(scenario(), 150))
    m1, m2 = service.monitors["V001"], service.monitors["V002"]
    assert m1.n_bad >= 2 * len(BAD) - 2  # both signals' Bad samples: missing
    assert m1.n_backwards >= 2 * (STEP_S / DT) - 4  # the repeated 20 s: dropped
    with Store(service.cfg.store_path) as s:
        events = [(e.event, e.cause) for e in s.journal("V001")]
        kinds = [e for e, _ in events]
        assert "gap" in kinds  # the Bad samples: a hole, the detector restarted
        step = [c for e, c in events if e == "clock_step"]
        assert len(step) == 1 and "went back by 19.9 s" in step[0], events
        h = s.history()
        for v in ("V001", "V002"):
            assert h[h["valve"] == v]["seq"].tolist() == list(range(1, s.state(v).window_seq + 1))
        assert s.state("V001").window_seq >= 5
        st2 = s.state("V002")
        assert st2.status is NE107.OFF_SPEC, st2.reasons
        assert any("input" in r and "range" in r for r in st2.reasons), st2.reasons
        assert m2.status is NE107.OFF_SPEC
