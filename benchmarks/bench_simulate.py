"""Simulator throughput in valve-samples per second, on 1 and 2 threads, with and without out=.

Usage: python benchmarks/bench_simulate.py [--valves 1000] [--samples 100000] [--repeats 5]
           [--threads 1,2]

For each thread count (``numba.set_num_threads``) it times ``simulate()`` on a batch of
healthy valves returning a fresh array, the same writing into a caller's buffer
(``out=``), and a batch with ramped faults into the buffer; and the bare kernel for
reference. Prints one JSON object with the median, the best and every time of each. The
speed-up of 2 threads over 1 is reported from the medians and from the best times: on a
machine shared with other work the best time is the better estimate of what the cores can
do, the median of what a user sees. On Linux it also reports the CPU seconds each OS thread
spent in the ``out=`` case: on a loaded machine the wall-clock speed-up is capped by the
scheduler's share, while an even split of unchanged total CPU time shows that the threads
divide the work.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections.abc import Callable

import numba
import numpy as np

from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, _kernel, simulate


def _times(fn: Callable[[], object], repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _thread_cpu_s() -> dict[str, float] | None:
    """CPU seconds (user + system) of each OS thread of this process, Linux only."""
    try:
        tick = os.sysconf("SC_CLK_TCK")
        out = {}
        for t in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{t}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            out[t] = (int(fields[11]) + int(fields[12])) / tick
        return out
    except (OSError, ValueError, IndexError):
        return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--valves", type=int, default=1000)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts")
    a = ap.parse_args()
    threads = [int(t) for t in a.threads.split(",")]
    rng = np.random.default_rng(a.seed)
    u = np.empty((a.valves, a.samples))
    for i in range(a.valves):
        u[i] = band_limited_uniform(a.samples, rng=rng)
    params = [ValveParams(friction=f) for f in rng.uniform(0.0, 0.15, a.valves)]
    faults = [
        [FaultSpec("friction", 0.1, 1000, 5000), FaultSpec("pressure_offset", -5.0, 2000)]
    ] * a.valves
    buf = np.empty_like(u)
    for t in threads:  # compile / load the cached kernels
        numba.set_num_threads(t)
        simulate(u[:4, :100_000], params[:4])

    nv = a.valves
    z, zi = np.zeros((nv, 3)), np.zeros((nv, 3), np.int64)
    ts, tc = np.full(nv, 2.0), np.ones(nv)
    f0 = np.array([p.friction for p in params])
    y0, finite = np.clip(u[:, 0], 0, 1), np.empty(nv, np.bool_)

    def kernel() -> None:
        _kernel._simulate_kernel(u, y0, ts, tc, f0, z, zi, zi, 0.1, buf, finite)

    cases: dict[str, Callable[[], object]] = {
        "healthy_new_array": lambda: simulate(u, params),
        "healthy_out": lambda: simulate(u, params, out=buf),
        "with_faults_out": lambda: simulate(u, params, faults=faults, out=buf),
    }
    results: dict[str, dict[str, object]] = {}
    for t in threads:
        numba.set_num_threads(t)
        row: dict[str, object] = {}
        for label, fn in cases.items():
            cpu0, proc0 = _thread_cpu_s(), time.process_time()
            times = _times(fn, a.repeats)
            cpu1, proc1 = _thread_cpu_s(), time.process_time()
            med, best = statistics.median(times), min(times)
            entry: dict[str, object] = {
                "median_s": med,
                "best_s": best,
                "times_s": times,
                "valve_samples_per_s_median": u.size / med,
                "valve_samples_per_s_best": u.size / best,
                "process_cpu_s": proc1 - proc0,
            }
            if label == "healthy_out" and cpu0 is not None and cpu1 is not None:
                busy = {k: v - cpu0.get(k, 0.0) for k, v in cpu1.items()}
                entry["cpu_s_per_os_thread"] = sorted(
                    (round(v, 3) for v in busy.values() if v > 0), reverse=True
                )
            row[label] = entry
        if t == 1:
            times = _times(kernel, a.repeats)
            row["serial_kernel_only"] = {
                "median_s": statistics.median(times),
                "best_s": min(times),
                "valve_samples_per_s_median": u.size / statistics.median(times),
            }
        results[f"threads_{t}"] = row
    speedup = {}
    if 1 in threads and 2 in threads:
        r1, r2 = results["threads_1"], results["threads_2"]
        for label in cases:
            one, two = r1[label], r2[label]
            assert isinstance(one, dict) and isinstance(two, dict)
            speedup[label] = {
                "median": one["median_s"] / two["median_s"],
                "best": one["best_s"] / two["best_s"],
            }
    print(
        json.dumps(
            {
                "benchmark": "simulator_throughput",
                "valves": a.valves,
                "samples": a.samples,
                "repeats": a.repeats,
                "threads": threads,
                "threading_layer": numba.threading_layer(),
                "target_speedup_2_threads": 1.8,
                "results": results,
                "speedup_2_over_1_threads": speedup,
                "python": platform.python_version(),
                "numpy": np.__version__,
                "numba": numba.__version__,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
