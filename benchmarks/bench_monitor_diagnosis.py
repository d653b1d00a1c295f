"""The monitor's diagnosis of a faulty window: time per window and what it finds; JSON.

Usage: python benchmarks/bench_monitor_diagnosis.py [--blocks 20] [--seed 0]

A small model of the paper's valve (2 lags, 2 sigmoids) with its healthy physical fit,
a simulated plant valve with friction 5 -> 10 % of stroke from 40 s (0.1 s samples,
160-sample windows), run through :class:`ValveMonitor` in blocks of 200 samples; each
faulty window is diagnosed as the monitor's worker thread does (``ValveMonitor.diagnose``,
the window and the one before it), timed one by one (wall clock, and the thread's CPU
time, which a loaded machine does not inflate). The first call (which imports scipy and
the numba kernels) is reported apart.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--blocks", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    from valvewatch.detection import CommonThreshold, detector_config
    from valvewatch.diagnosis import identify_valve
    from valvewatch.excitation import band_limited_uniform
    from valvewatch.live import Store, ValveMonitor, load_config
    from valvewatch.live._plant import PlantFault, PlantSimulator
    from valvewatch.model import NarxPredictor
    from valvewatch.valve import simulate

    g = np.random.default_rng(a.seed)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=a.seed)
    m.fit(u, y)
    m.detector_ = detector_config(CommonThreshold(0.05), window=160, dt=0.1)
    m.physical_fit_ = identify_valve(u, y, 0.1, rng=a.seed).to_dict()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        m.save(root / "v.json")
        (root / "m.toml").write_text(
            '[source]\nendpoint = "opc.tcp://127.0.0.1:4840"\n'
            'namespace = "urn:valvewatch:sim-plant"\n[store]\npath = "store"\n'
            '[[valve]]\nname = "V001"\nmodel = "v.json"\ninput = "Plant/V001/Input"\n'
            'position = "Plant/V001/Position"\ninput_range = [20.0, 100.0]\n'
            "position_range = [0.0, 100.0]\n"
        )
        cfg = load_config(root / "m.toml")
        faults = [PlantFault("V001", "friction", 0.10, 40.0)]
        sim = PlantSimulator(1, dt=0.1, noise_std=0.002, faults=faults, rng=a.seed + 11)
        mon = ValveMonitor(cfg.valves[0])
        times, cpu, sizes, faults_found = [], [], [], []
        with Store(cfg.store_path, create=True, monitor=True) as store:
            for blk in range(a.blocks):
                b = sim.next_block(200)
                for j in range(200):
                    t = 1.8e9 + (200 * blk + j) * 0.1
                    mon.add("input", t, float(b.pressure_kpa[0, j]))
                    mon.add("position", t, float(b.position_pct[0, j]))
                mon.process()
                for pw in mon.undiagnosed():
                    t, c = time.perf_counter(), time.thread_time()
                    d = mon.diagnose(pw)
                    times.append(time.perf_counter() - t)
                    cpu.append(time.thread_time() - c)
                    mon.set_diagnosis(pw, d)
                    faults_found.append(d.fault)
                    sizes.append(d.size)
                mon.commit(store)
    rest = times[1:]
    print(
        json.dumps(
            {
                "faulty_windows": len(times),
                "first_call_s": round(times[0], 4) if times else None,
                "median_s": round(statistics.median(rest), 4) if rest else None,
                "p90_s": round(float(np.quantile(rest, 0.9)), 4) if rest else None,
                "max_s": round(max(rest), 4) if rest else None,
                "cpu_median_s": round(statistics.median(cpu[1:]), 4) if rest else None,
                "top_faults": sorted(set(map(str, faults_found))),
                "friction_size_pct": {
                    "median": round(statistics.median([s for s in sizes if s is not None]), 3),
                    "min": round(min(s for s in sizes if s is not None), 3),
                    "max": round(max(s for s in sizes if s is not None), 3),
                },
                "seed": a.seed,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
