"""DAMADICS Step I isolation, end to end: wall and CPU time, one core.

Usage: python benchmarks/bench_damadics_isolation.py [--seed 0] [--repeats 1] [--physical]
Does what ``valvewatch benchmark damadics --isolation`` does: trains the detector, simulates
the 108 training faults, fits the signature classifier and isolates all 44 Step I scenarios
(with ``--physical`` also the physical ranking's validation and fits). Prints one JSON
object with the median wall and CPU times, the load average and the counts.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from valvewatch.evaluation import STEP1_SCENARIOS, benchmark_damadics, isolate_damadics


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--physical", action="store_true")
    a = ap.parse_args()
    benchmark_damadics("A3", seed=a.seed, scenarios=STEP1_SCENARIOS[:1])  # compile
    walls, cpus = [], []
    res = None
    load = [os.getloadavg()]
    for _ in range(a.repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        res = isolate_damadics("A3", seed=a.seed, physical=a.physical)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        load.append(os.getloadavg())
    assert res is not None
    print(
        json.dumps(
            {
                "seed": a.seed,
                "repeats": a.repeats,
                "physical": a.physical,
                "wall_s": statistics.median(walls),
                "cpu_s": statistics.median(cpus),
                "counts": res.counts(),
                "load_average": load,
                "python": platform.python_version(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
