"""The simulated test plant's check: degrading valves found in time, healthy valves Good.

For each seed, simulates a plant (``--valves`` x ``--hours`` at 1 s, the first quarter
healthy: ``fleet simulate``'s layout), trains one model per valve on its healthy span
with ``--train-options``, scores every valve and compares the summary with the plant's
truth: every degrading valve must be Maintenance required with its alarm after the
fault's onset and before the end of its ramp (the documented detection delay); every
healthy valve must be Good. Prints one JSON object: per seed and over all seeds, the
counts, the alarm delays and the healthy valves' faulty-window fractions.

Usage: python benchmarks/check_plant.py [--valves 10] [--hours 6] [--seeds 1 2 3 4]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import pandas as pd

from valvewatch.fleet import fleet_detect, fleet_train, read_manifest, simulate_fleet

T0 = pd.Timestamp("2026-01-01T00:00:00Z").timestamp()  # the test plant's first sample


def _check(root: Path, args: argparse.Namespace, seed: int) -> dict[str, Any]:
    opts = dict(o.split("=", 1) for o in args.train_options)
    simulate_fleet(args.valves, root, days=args.hours / 24, dt=1.0, manifest_options=opts, rng=seed)
    m = read_manifest(root / "manifest.csv")
    t = time.perf_counter()
    tr = fleet_train(m, root / "models", workers=args.workers)
    de = fleet_detect(m, root / "models", root / "results", workers=args.workers)
    seconds = time.perf_counter() - t
    truth = pd.read_csv(root / "truth.csv").set_index("valve")
    summary = pd.read_parquet(root / "results" / "summary.parquet").set_index("valve")
    found, late, missed, flagged, delays, fractions = [], [], [], [], [], []
    for valve, v in truth.iterrows():
        s = summary.loc[valve]
        if v["fault"] == "none":
            fractions.append(float(s["faulty_fraction"]))
            if s["status"] != "Good":
                flagged.append(str(valve))
        elif s["status"] != "Maintenance required":
            missed.append(str(valve))
        else:
            delay = float(s["alarm_time_s"] - (T0 + v["onset_s"]))
            delays.append(delay)
            (found if 0 <= delay <= v["ramp_s"] else late).append(str(valve))
    return {
        "seed": seed,
        "degrading": int((truth["fault"] != "none").sum()),
        "found_in_time": found,
        "found_outside_the_delay": late,
        "missed": missed,
        "healthy": int((truth["fault"] == "none").sum()),
        "healthy_flagged": flagged,
        "alarm_delays_s": [round(d) for d in delays],
        "ramp_s": sorted({round(float(r)) for r in truth["ramp_s"] if r == r and r > 0}),
        "healthy_faulty_fractions": [round(f, 4) for f in fractions],
        "failed_valves": [o.valve for o in tr.failed + de.failed],
        "train_and_detect_s": round(seconds, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--valves", type=int, default=10)
    ap.add_argument("--hours", type=float, default=6.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--train-options", nargs="*", default=["sigmoids=2", "starts=1"])
    args = ap.parse_args()
    runs: list[dict[str, Any]] = []
    for seed in args.seeds:
        with tempfile.TemporaryDirectory() as tmp:
            runs.append(_check(Path(tmp), args, seed))
    delays = [d for r in runs for d in r["alarm_delays_s"]]
    fractions = [f for r in runs for f in r["healthy_faulty_fractions"]]
    total = {
        "degrading": sum(r["degrading"] for r in runs),
        "found_in_time": sum(len(r["found_in_time"]) for r in runs),
        "healthy": sum(r["healthy"] for r in runs),
        "healthy_flagged": sum(len(r["healthy_flagged"]) for r in runs),
        "alarm_delay_s": {
            "min": min(delays, default=None),
            "median": statistics.median(delays) if delays else None,
            "max": max(delays, default=None),
        },
        "healthy_faulty_fraction_max": max(fractions, default=None),
        "healthy_at_zero_faulty": sum(f == 0 for f in fractions),
    }
    out = {"valves": args.valves, "hours": args.hours, "train_options": args.train_options}
    print(json.dumps({**out, "total": total, "runs": runs}, indent=2))


if __name__ == "__main__":
    main()
