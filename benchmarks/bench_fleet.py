"""Fleet throughput: fleet detect samples/s with 1 and 2 workers, fleet train valves/minute.

Simulates a plant (``--valves`` x ``--days`` at ``--dt``), trains one model per valve
with the fast options of ``--train-options`` (timed: valves/minute), optionally a few
valves with the full default training options (``--full-train-valves``), then scores
the whole plant with 1 and with 2 local workers (timed from the start of the run, so
the cost of starting the worker processes and reading the files is included) and
prints one JSON object, with an extrapolation to a 10 000-valve, 1-year backfill.

    python benchmarks/bench_fleet.py --valves 200 --days 1
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from valvewatch.fleet import fleet_detect, fleet_train, read_manifest, simulate_fleet

FAST = {"sigmoids": "2", "starts": "1"}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--valves", type=int, default=200)
    p.add_argument("--days", type=float, default=1.0)
    p.add_argument("--dt", type=float, default=1.0)
    p.add_argument("--train-s", type=float, default=3600.0, help="healthy span trained on, s")
    p.add_argument("--full-train-valves", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--keep", default=None, help="folder to keep the plant in")
    p.add_argument(
        "--detect-only", action="store_true", help="reuse the plant and models in --keep"
    )
    a = p.parse_args()
    root = Path(a.keep or tempfile.mkdtemp(prefix="bench-fleet-"))
    out: dict[str, object] = {
        "valves": a.valves,
        "days": a.days,
        "dt_s": a.dt,
        "cores": len(os.sched_getaffinity(0)),
        "train_options": FAST,
        "train_span_s": a.train_s,
    }
    if a.detect_only:
        a.full_train_valves = 0
    t0 = time.perf_counter()
    if not a.detect_only:
        simulate_fleet(
            a.valves,
            root,
            days=a.days,
            dt=a.dt,
            healthy_s=a.train_s,
            manifest_options=FAST,
            rng=a.seed,
        )
    out["simulate_s"] = round(time.perf_counter() - t0, 2)
    m = read_manifest(root / "manifest.csv")
    t0 = time.perf_counter()
    tr = fleet_train(m, root / "models", workers=2, force=not a.detect_only)
    t_train = time.perf_counter() - t0
    out["train_2_workers_s"] = round(t_train, 2)
    out["train_valves_per_minute"] = round(60 * a.valves / t_train, 1)
    out["train_failed"] = len(tr.failed)
    if a.detect_only:  # the models were current: nothing was trained
        for k in ("simulate_s", "train_2_workers_s", "train_valves_per_minute"):
            out.pop(k)
    if a.full_train_valves:
        k = a.full_train_valves
        full = root / "manifest-full.csv"
        lines = (root / "manifest.csv").read_text().splitlines()
        head = lines[0].split(",")
        keep = [i for i, c in enumerate(head) if c not in FAST]
        full.write_text(
            "\n".join(",".join(r.split(",")[i] for i in keep) for r in lines[: k + 1]) + "\n"
        )
        t0 = time.perf_counter()
        fleet_train(read_manifest(full), root / "models-full", workers=2, force=True)
        t_full = time.perf_counter() - t0
        out["full_train_valves"] = k
        out["full_train_valves_per_minute"] = round(60 * k / t_full, 2)
    samples = {}
    for w in (1, 2):
        res_dir = root / f"results-{w}"
        shutil.rmtree(res_dir, ignore_errors=True)
        t0 = time.perf_counter()
        run = fleet_detect(m, root / "models", res_dir, workers=w, force=True)
        dt_run = time.perf_counter() - t0
        busy = sum(o.seconds for o in run.outcomes)
        cpu = sum(o.cpu_seconds for o in run.outcomes)
        out[f"detect_{w}_workers_job_s_per_valve"] = round(busy / a.valves, 4)
        out[f"detect_{w}_workers_job_cpu_s_per_valve"] = round(cpu / a.valves, 4)
        out[f"detect_{w}_workers_cpu_share"] = round(cpu / busy, 3)
        samples[w] = run.samples / dt_run
        out[f"detect_{w}_workers_s"] = round(dt_run, 2)
        out[f"detect_{w}_workers_samples_per_s"] = round(run.samples / dt_run)
        out["detect_samples"] = run.samples
        out["detect_failed"] = len(run.failed)
    out["detect_speedup_2_over_1"] = round(samples[2] / samples[1], 3)
    # the speed-up the two workers would have with a core each: the ratio of the work
    # rates when each job gets its core (samples per CPU second, times the workers)
    out["detect_speedup_2_over_1_per_cpu"] = round(
        2
        * out["detect_1_workers_job_cpu_s_per_valve"]
        / out["detect_2_workers_job_cpu_s_per_valve"],
        3,
    )
    try:
        out["load_average_1min"] = os.getloadavg()[0]
    except OSError:  # pragma: no cover
        pass
    # extrapolation to 10 000 valves x 1 year, scaled linearly with workers (valves are
    # independent): from one worker's wall-clock rate while its jobs ran (without the
    # one-off start of the worker processes; on a shared machine, a lower bound), and
    # from its rate per CPU second (a worker with a core of its own)
    total = 10_000 * 365 * 86400 / a.dt
    overnight = 8 * 3600
    n1 = out["detect_samples"]
    wall = n1 / (out["detect_1_workers_job_s_per_valve"] * a.valves)
    cpu = n1 / (out["detect_1_workers_job_cpu_s_per_valve"] * a.valves)
    out["detect_1_worker_steady_samples_per_s"] = round(wall)
    out["detect_1_worker_samples_per_cpu_s"] = round(cpu)
    out["backfill_10000_valves_1_year_samples"] = total
    for name, rate in (("wall", wall), ("cpu", cpu)):
        out[f"backfill_worker_hours_{name}"] = round(total / rate / 3600, 1)
        out[f"backfill_workers_for_8_hours_{name}"] = int(-(-total // (rate * overnight)))
    if not a.detect_only:
        train_per_valve_s = 2 * t_train / a.valves  # 2 workers
        out["train_10000_valves_worker_hours_fast_options"] = round(
            10_000 * train_per_valve_s / 3600, 1
        )
    print(json.dumps(out, indent=1))
    if not a.keep:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
