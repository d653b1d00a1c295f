"""Simulator throughput in valve-samples per second on one core.

Usage: python benchmarks/bench_simulate.py [--valves 1000] [--samples 100000] [--repeats 5]
Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--valves", type=int, default=1000)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    u = np.empty((a.valves, a.samples))
    for i in range(a.valves):
        u[i] = band_limited_uniform(a.samples, rng=rng)
    params = [ValveParams(friction=f) for f in rng.uniform(0.0, 0.15, a.valves)]
    simulate(u[:2, :100], params[:2])  # compile / load the cached kernel
    results = {}
    for label, faults in (("healthy", ()), ("with_faults", None)):
        if faults is None:
            faults = [
                [FaultSpec("friction", 0.1, 1000, 5000), FaultSpec("pressure_offset", -5.0, 2000)]
            ] * a.valves
        times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            simulate(u, params, faults=faults)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        results[label] = {
            "median_s": med,
            "times_s": times,
            "valve_samples_per_s": a.valves * a.samples / med,
        }
    print(
        json.dumps(
            {
                "benchmark": "simulator_throughput",
                "valves": a.valves,
                "samples": a.samples,
                "repeats": a.repeats,
                "threads": 1,
                "target_valve_samples_per_s": 50e6,
                "results": results,
                "python": platform.python_version(),
                "numpy": np.__version__,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
