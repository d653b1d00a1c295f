"""Peak resident memory of the monitor process: three valves over OPC UA, hostile clocks.

A simulated plant (``SimPlantServer`` on 127.0.0.1, in this process) publishes three
valves at ``--speed`` times real time for ``--seconds`` simulated seconds; V002 gets an
input offset of -8 kPa at 80 s (so its faulty windows are diagnosed), and, unless
``--no-clock-steps``, V002's input and V003's input and position send one sample
stamped a year ahead at 40 s. The monitor is the command (``python -m valvewatch
monitor CONFIG``) in its own process. Once every valve's windows reach the end of the
run, the monitor's ``VmHWM`` (peak resident set, Linux) and ``VmRSS`` are read, it is
stopped with SIGTERM, and one JSON object is printed, with the monitor's CPU time.
``--repeats`` runs that many times and adds the median.

The model is the one of the live tests (NARX, orders 2 and 2, two sigmoid units,
threshold 0.05, windows of 160 samples at 0.1 s) with the healthy valve's physical fit,
as ``train`` stores it, so that the faulty windows are diagnosed. The JSON also says
how many windows were judged faulty and how many of those carry a diagnosis.

Usage: python benchmarks/bench_monitor_memory.py [--seconds 400] [--speed 10] [--repeats 3]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SRC = Path(__file__).resolve().parents[1] / "src"
YEAR = 365 * 86400.0
DT = 0.1

CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"
reconnect_min_s = 0.2
reconnect_max_s = 1.0

[store]
path = "store"
flush_s = 0.5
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


def _model(path: Path) -> None:
    from valvewatch.detection import CommonThreshold, detector_config
    from valvewatch.diagnosis import identify_valve
    from valvewatch.excitation import band_limited_uniform
    from valvewatch.model import NarxPredictor, ValveModel
    from valvewatch.valve import simulate

    g = np.random.default_rng(0)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)
    ValveModel(
        m,
        detector=detector_config(CommonThreshold(0.05), window=160, dt=DT),
        physical_fit=identify_valve(u, y, DT, rng=0).to_dict(),  # the faulty windows diagnosed
    ).save(path)


def _status(pid: int) -> dict[str, float]:
    out = {}
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            key = line.split(":")[0]
            if key in ("VmHWM", "VmRSS"):
                out[key] = int(line.split()[1]) / 1024
    return out


def _cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def _run(folder: Path, seconds: float, speed: float, steps: bool) -> dict[str, object]:
    from valvewatch.live import Store
    from valvewatch.live._plant import PlantFault, PlantSimulator
    from valvewatch.live.opcua._simplant import SimPlantServer

    sim = PlantSimulator(
        3, dt=DT, noise_std=0.002, faults=[PlantFault("V002", "offset", -8.0, 80.0)], rng=9
    )
    clock = [("V002", "Input", 40.0, YEAR), ("V003", "Input", 40.0, YEAR),
             ("V003", "Position", 40.0, YEAR)] if steps else []  # fmt: skip
    plant = SimPlantServer(
        sim, "opc.tcp://127.0.0.1:0", speed=speed, duration_s=seconds, clock_steps=clock
    )
    await plant.start()
    cfg = folder / "monitor.toml"
    valves = "".join(VALVE.format(name=n) for n in sim.names)
    cfg.write_text(CONFIG.format(endpoint=plant.endpoint) + valves)
    code = "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-c", code, "monitor", str(cfg), cwd=folder,
        stdout=asyncio.subprocess.DEVNULL, stderr=asyncio.subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )  # fmt: skip
    assert proc.stderr is not None
    try:
        while "subscribed" not in (await asyncio.wait_for(proc.stderr.readline(), 120)).decode():
            assert proc.returncode is None, "the monitor ended before subscribing"
        idle = _status(proc.pid)
        t0 = time.perf_counter()
        await plant.run(duration_s=seconds)
        last = plant.source_time(plant.samples_published - 1)
        while True:
            with Store(folder / "store") as s:
                states = [s.state(v) for v in sim.names]
                h = s.history()
            if all(st and st.last_sample_time and st.last_sample_time > last - 32 for st in states):
                break
            await asyncio.sleep(0.5)
        mem, cpu = _status(proc.pid), _cpu_s(proc.pid)
        wall = time.perf_counter() - t0
        proc.send_signal(signal.SIGTERM)
        code_ = await asyncio.wait_for(proc.wait(), 60)
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
        await plant.stop()
    return {
        "vm_hwm_mb": round(mem["VmHWM"], 1),
        "vm_rss_end_mb": round(mem["VmRSS"], 1),
        "vm_rss_subscribed_mb": round(idle["VmRSS"], 1),
        "monitor_cpu_s": round(cpu, 2),
        "run_wall_s": round(wall, 1),
        "exit_status": code_,
        "faulty_windows": int(h["faulty"].sum()),
        "diagnosed_windows": int((h["faulty"] & h["diagnosis_fault"].notna()).sum()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=400.0, help="simulated seconds")
    ap.add_argument("--speed", type=float, default=10.0, help="times real time")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--no-clock-steps", action="store_true", help="no year-ahead stamps")
    a = ap.parse_args()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "v.json"
        _model(model)
        for i in range(a.repeats):
            folder = Path(tmp) / f"run{i}"
            folder.mkdir()
            (folder / "v.json").write_bytes(model.read_bytes())
            runs.append(asyncio.run(_run(folder, a.seconds, a.speed, not a.no_clock_steps)))
    out: dict[str, object] = {
        "seconds": a.seconds,
        "speed": a.speed,
        "valves": 3,
        "clock_steps": not a.no_clock_steps,
        "runs": runs,
        "median_vm_hwm_mb": statistics.median(float(r["vm_hwm_mb"]) for r in runs),  # type: ignore[arg-type]
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
