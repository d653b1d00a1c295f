"""Time of the closed-loop simulator: one hour of a loop at a 0.1 s step, per valve model.

Runs :func:`valvewatch.closedloop.simulate_loop` in one process after a warm-up call (the
compiled kernels are loaded from numba's cache, or compiled, before timing), several times,
and prints one JSON object with the CPU and wall times of each run and their medians, and the
machine's load average. Target: a 1-hour record of the paper's valve at 0.1 s in well under a
second.

Usage: python benchmarks/bench_closed_loop.py [--repeats 5] [--duration 3600] [--dt 0.1]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

from valvewatch.closedloop import (
    Historian,
    LoadDisturbance,
    damadics_valve,
    paper_valve,
    simulate_loop,
)


def _time(valve_name: str, duration: float, dt: float, repeats: int) -> dict[str, object]:
    valve = paper_valve() if valve_name == "paper" else damadics_valve()
    kwargs = {
        "dt": dt,
        "valve": valve,
        "load": LoadDisturbance(walk_std=0.1),
        "historian": Historian(position_noise_std=0.002, quantum=0.001, spike_fraction=0.01),
        "pv_noise_std": 0.1,
    }
    simulate_loop(60.0, rng=0, **kwargs)  # warm-up: load or compile the kernels
    cpu, wall = [], []
    for seed in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        simulate_loop(duration, rng=seed, **kwargs)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return {
        "valve": valve_name,
        "steps": round(duration / dt),
        "cpu_s": cpu,
        "wall_s": wall,
        "cpu_median_s": statistics.median(cpu),
        "wall_median_s": statistics.median(wall),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--dt", type=float, default=0.1)
    a = ap.parse_args()
    runs = [_time(v, a.duration, a.dt, a.repeats) for v in ("paper", "damadics")]
    out = {
        "duration_s": a.duration,
        "dt": a.dt,
        "runs": runs,
        "load_average": os.getloadavg(),
        "cpu_count": os.cpu_count(),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
