"""The whole DAMADICS Step I benchmark, end to end: wall and CPU time, one core.

Usage: python benchmarks/bench_damadics_benchmark.py [--actuator A3] [--seed 0] [--repeats 1]
Trains the two-residual detector on healthy simulated data and runs all 44 Step I scenarios
(what ``valvewatch benchmark damadics`` does). Prints one JSON object with the median wall
time, the CPU time and the simulated actuator-seconds per CPU second.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from valvewatch.evaluation import STEP1_SCENARIOS, benchmark_damadics


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--actuator", default="A3")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=1)
    a = ap.parse_args()
    benchmark_damadics(a.actuator, seed=a.seed, scenarios=STEP1_SCENARIOS[:1])  # compile
    walls, cpus = [], []
    res = None
    for _ in range(a.repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        res = benchmark_damadics(a.actuator, seed=a.seed)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    assert res is not None
    # healthy records (1 h + 2 h) and every scenario from 0 to its horizon
    simulated = 3 * 3600 + sum(s.n_samples for s in STEP1_SCENARIOS)
    cpu = statistics.median(cpus)
    print(
        json.dumps(
            {
                "actuator": a.actuator,
                "seed": a.seed,
                "repeats": a.repeats,
                "wall_s": statistics.median(walls),
                "cpu_s": cpu,
                "simulated_actuator_s": simulated,
                "actuator_s_per_cpu_s": simulated / cpu,
                "summary": res.counts(),
                "load_average": os.getloadavg(),
                "python": platform.python_version(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
