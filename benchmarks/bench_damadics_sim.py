"""DAMADICS actuator simulator throughput: simulated actuator-seconds per second, one core.

Usage: python benchmarks/bench_damadics_sim.py [--seconds 3600] [--valves 1 8] [--repeats 5]
Drives actuator A3 with DABLib's DGen test signals (CV 0.5 + 0.25 sin(2 pi 0.01 t), P1, P2
sines, T1 43 degC), integrated at 0.0025 s and sampled at 1 s, with and without noise and
with one fault; each run includes the default 300 s of settling. Prints one JSON object with
the median wall and CPU time of each case, and the load average before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numba
import numpy as np

from valvewatch.valve.damadics import ActuatorFault, simulate_actuator


def dgen(seconds: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(seconds, dtype=float)
    return (
        0.5 + 0.25 * np.sin(2 * np.pi * 0.01 * t),
        3.5e6 + 175000 * np.sin(2 * np.pi * 0.1 * t),
        2.6e6 + 26000 * np.sin(2 * t),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=int, default=3600)
    ap.add_argument("--valves", type=int, nargs="+", default=[1, 8])
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    load_before = os.getloadavg()
    cv, p1, p2 = dgen(a.seconds)
    simulate_actuator(cv[:10], p1[:10], p2[:10], 43.0, rng=0)  # compile / load the cache
    results = {}
    for nv in a.valves:
        cvb = np.broadcast_to(cv, (nv, cv.size))
        for label, kw in (
            ("noise_free", {"noise": False}),
            ("noise", {"noise": True, "rng": 0}),
            ("noise_fault_f16", {"noise": True, "rng": 0,
                                 "faults": [ActuatorFault("f16", 0.5, 900.0)]}),
        ):  # fmt: skip
            times, cpus = [], []
            for _ in range(a.repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                simulate_actuator(cvb, p1, p2, 43.0, **kw)  # type: ignore[arg-type]
                times.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
            med = statistics.median(times)
            cpu = statistics.median(cpus)
            results[f"{nv}_valves_{label}"] = {
                "valves": nv,
                "median_s": med,
                "times_s": times,
                "median_cpu_s": cpu,
                "actuator_seconds_per_s": nv * a.seconds / med,
                "actuator_seconds_per_cpu_s": nv * a.seconds / cpu,
                "internal_steps_per_s": nv * a.seconds * 400 / med,
            }
    print(
        json.dumps(
            {
                "benchmark": "damadics_simulator_throughput",
                "actuator": "A3",
                "simulated_seconds": a.seconds,
                "dt_s": 1.0,
                "internal_dt_s": 0.0025,
                "repeats": a.repeats,
                "threads": numba.config.NUMBA_NUM_THREADS,
                "results": results,
                "load_average_before": load_before,
                "load_average_after": os.getloadavg(),
                "python": platform.python_version(),
                "numpy": np.__version__,
                "numba": numba.__version__,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
