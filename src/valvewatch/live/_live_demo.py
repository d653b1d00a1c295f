"""``valvewatch demo --live``: the live path end to end on the loopback interface (needs asyncua).

:func:`run_live_demo` trains a small predictor of the paper's valve on simulated healthy
data and calibrates its one-class rule (1 % false alarms), starts the simulated plant
(:class:`SimPlantServer`) with a few valves, one of which (``V002``) develops friction
from 5 % to 10 %, runs the monitor (:class:`MonitorService`) against it faster than
real time with its own OPC UA server, reports every alarm change as it happens with
the valve's NE 107 status, reads each valve's ``DeviceHealth`` back over OPC UA as a
control system would, and stops everything cleanly. Everything runs in one event loop
on 127.0.0.1 with ports chosen by the system.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import ValvewatchError
from .._validation import Interval, check
from ..detection import calibrate_one_class_rule, detector_config
from ..excitation import band_limited_uniform
from ..ne107 import NE107
from ..valve import simulate
from ._plant import PlantFault, PlantSimulator
from .alarms import Transition
from .config import load_config
from .opcua import MONITOR_NAMESPACE, MonitorService, SimPlantServer, status_node_id
from .store import Store, WindowRecord

__all__ = ["LiveDemoResult", "run_live_demo"]

logger = logging.getLogger(__name__)

DT = 0.1
WINDOW = 160
FAULT_VALVE = "V002"
FAULT_START_S = 60.0
FAULT_RAMP_S = 30.0
NOISE_STD = 0.002

_CONFIG = """\
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"
reconnect_min_s = 0.2
reconnect_max_s = 1.0

[store]
path = "store"
flush_s = 0.25

[server]
endpoint = "opc.tcp://127.0.0.1:0"
"""

_VALVE = """
[[valve]]
name = "{name}"
model = "model.json"
input = "Plant/{name}/Input"
position = "Plant/{name}/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
"""


@dataclass(frozen=True)
class LiveDemoResult:
    """What the live demo saw.

    Attributes
    ----------
    raised : dict
        Valve -> simulated time (s from the plant's start) at which its alarm was
        raised; only valves that raised one.
    health : dict
        Valve -> ``(DeviceHealth, AlarmState)`` read over OPC UA from the monitor's
        server at the end.
    windows : dict
        Valve -> windows judged.
    simulated_s, wall_s : float
        Simulated time published, and the wall-clock time of the whole run, s.
    monitor_endpoint : str
        Where the monitor's server was.
    """

    raised: dict[str, float]
    health: dict[str, tuple[int, str]]
    windows: dict[str, int]
    simulated_s: float
    wall_s: float
    monitor_endpoint: str
    lines: list[str] = field(default_factory=list)


def _train(seed: int) -> Any:
    """A small predictor of the paper's valve with a calibrated one-class rule, and the
    healthy valve's physical fit (as ``train`` stores it), so that alarms are diagnosed."""
    from ..diagnosis import identify_valve
    from ..model import NarxPredictor, ValveModel

    g = [np.random.default_rng([seed, i]) for i in range(2)]
    u = band_limited_uniform(3000, rng=g[0])
    y = simulate(u, dt=DT, noise_std=NOISE_STD, rng=g[0])
    model = NarxPredictor(na=1, nb=1, n_sigmoids=4, n_starts=1, analysis=False, rng=seed)
    model.fit(u, y)
    uc = band_limited_uniform(6000, rng=g[1])
    yc = simulate(uc, dt=DT, noise_std=NOISE_STD, rng=g[1])
    rule = calibrate_one_class_rule(model, uc, yc, false_alarm_rate=0.01, window=WINDOW)
    detector = detector_config(
        rule, window=WINDOW, calibration_step=rule.calibration_step_, dt=DT,
        calibration_samples=uc.size,
    )  # fmt: skip
    fit = identify_valve(u, y, DT, rng=seed).to_dict()
    return ValveModel(model, detector=detector, physical_fit=fit)


async def _read_health(endpoint: str, valves: list[str]) -> dict[str, tuple[int, str]]:
    """Each valve's DeviceHealth and AlarmState, read as a client would."""
    from asyncua import Client

    out = {}
    async with Client(endpoint, timeout=10) as client:
        ns = await client.get_namespace_index(MONITOR_NAMESPACE)
        for v in valves:
            h = await client.get_node(status_node_id(ns, v, "DeviceHealth")).read_value()
            a = await client.get_node(status_node_id(ns, v, "AlarmState")).read_value()
            out[v] = (int(h), str(a))
    return out


async def _wait(predicate: Callable[[], bool], timeout: float, what: str) -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    while not predicate():
        if loop.time() > end:
            raise ValvewatchError(f"demo --live: timed out waiting for {what}")
        await asyncio.sleep(0.05)


def run_live_demo(
    folder: str | Path,
    *,
    valves: int = 4,
    speed: float = 20.0,
    simulated_s: float = 200.0,
    seed: int = 0,
    say: Callable[[str], None] | None = None,
) -> LiveDemoResult:
    """Run the live demo (see the module's description) with its files in ``folder``.

    Parameters
    ----------
    folder : str or path-like
        An existing folder for the model, the monitor's configuration and its store.
    valves : int
        Valves of the plant, 2..50; ``V002`` develops friction (5 % -> 10 % over 30 s
        from 60 s), the others stay healthy.
    speed : float
        Simulated seconds per wall-clock second (> 0).
    simulated_s : float
        Simulated time to publish, s (>= 120, so that the fault has time to show).
    seed : int
        Seed of the training data, the model and the plant.
    say : callable, optional
        Called with each line of the report as it happens.

    Returns
    -------
    LiveDemoResult
    """
    check("run_live_demo", "valves", valves, Interval(int, 2, 50))
    check("run_live_demo", "simulated_s", simulated_s, Interval(float, 120, None))
    return asyncio.run(_run(Path(folder), valves, float(speed), float(simulated_s), seed, say))


async def _run(
    folder: Path,
    n: int,
    speed: float,
    simulated_s: float,
    seed: int,
    say: Callable[[str], None] | None,
) -> LiveDemoResult:
    t0 = time.perf_counter()
    lines: list[str] = []

    def out(text: str) -> None:
        lines.append(text)
        if say is not None:
            say(text)

    out("training a small predictor of the paper's valve and calibrating it (1 % false alarms)")
    _train(seed).save(folder / "model.json")
    fault = PlantFault(FAULT_VALVE, "friction", 0.10, FAULT_START_S, FAULT_RAMP_S)
    sim = PlantSimulator(n, dt=DT, noise_std=NOISE_STD, faults=[fault], rng=seed)
    plant = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=speed, duration_s=simulated_s)
    await plant.start()
    try:
        text = _CONFIG.format(endpoint=plant.endpoint) + "".join(
            _VALVE.format(name=v) for v in sim.names
        )
        (folder / "monitor.toml").write_text(text, encoding="utf-8")
        cfg = load_config(folder / "monitor.toml")
        raised: dict[str, float] = {}

        def changed(valve: str, _recs: list[WindowRecord], trans: list[Transition]) -> None:
            assert plant.start_time is not None
            for t in trans:
                st, at = service.monitors[valve].status, t.time - plant.start_time
                if t.to_state.value == "unacknowledged" and valve not in raised:
                    raised[valve] = at
                out(
                    f"  t = {at:6.1f} s  {valve}  alarm {t.from_state.value} -> "
                    f"{t.to_state.value} ({t.cause}); NE 107: {st.label} ({int(st)})"
                    + (f"\n{'':<14}  {valve}  diagnosis: {t.diagnosis}" if t.diagnosis else "")
                )

        service = MonitorService(cfg, on_windows=changed)
        task = asyncio.ensure_future(service.run(handle_signals=False))
        try:
            await _wait(
                lambda: bool(service.connected and service.server and service.server.port),
                30.0,
                "the monitor to subscribe",
            )
            assert service.server is not None
            out(
                f"plant: {n} valves at {plant.endpoint}, x{speed:g} real time; {FAULT_VALVE}: "
                f"friction 5 % -> 10 % from {FAULT_START_S:g} s over {FAULT_RAMP_S:g} s"
            )
            out(f"monitor: status served at {service.server.endpoint} (Objects/valvewatch/...)")
            await plant.run(duration_s=simulated_s)
            await asyncio.sleep(3 * cfg.flush_s)  # the last samples, judged and published
            health = await _read_health(service.server.endpoint, list(sim.names))
            endpoint = service.server.endpoint
        finally:
            service.stop()
            with contextlib.suppress(asyncio.TimeoutError):
                await asyncio.wait_for(task, 20.0)
    finally:
        await plant.stop()
    with Store(cfg.store_path) as store:
        windows = {v: store.state(v).window_seq for v in sim.names}  # type: ignore[union-attr]
    out(f"read over OPC UA from {endpoint}:")
    for v, (h, a) in health.items():
        out(f"  {v}  DeviceHealth {h} ({NE107(h).label})  AlarmState {a}  {windows[v]} windows")
    return LiveDemoResult(
        raised=raised,
        health=health,
        windows=windows,
        simulated_s=plant.samples_published * DT,
        wall_s=time.perf_counter() - t0,
        monitor_endpoint=endpoint,
        lines=lines,
    )
