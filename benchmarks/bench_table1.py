"""Wall time of ``valvewatch reproduce table1 --trials 1000``, training included.

Runs the command as a user would (a fresh process each time, so imports and loading the
compiled kernels count), several times, and prints one JSON object with every run, the
median (target: at most 10 s on a 2-core machine) and the success rates of the last run.
Also times the two phases in one process: training the predictor and the Table 1 protocol.

Usage: python benchmarks/bench_table1.py [--repeats 5] [--trials 1000] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time


def _command(trials: int, seed: int) -> list[str]:
    return [
        sys.executable,
        "-c",
        "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))",
        "-q",
        "reproduce",
        "table1",
        "--trials",
        str(trials),
        "--seed",
        str(seed),
        "--json",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    cmd = _command(a.trials, a.seed)
    subprocess.run(cmd, check=True, capture_output=True)  # warm the numba cache once
    runs, last = [], None
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        runs.append(time.perf_counter() - t0)
        last = json.loads(done.stdout)

    from valvewatch.evaluation import table1, train_paper_predictor

    train_s, table_s = [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        model, _ = train_paper_predictor(seed=a.seed)
        t1 = time.perf_counter()
        table1(model, trials=a.trials, seed=a.seed)
        train_s.append(t1 - t0)
        table_s.append(time.perf_counter() - t1)

    assert last is not None
    print(
        json.dumps(
            {
                "benchmark": "reproduce table1",
                "command": f"valvewatch reproduce table1 --trials {a.trials} --seed {a.seed}",
                "repeats": a.repeats,
                "wall_s": runs,
                "median_wall_s": statistics.median(runs),
                "target_s": 10.0,
                "in_process_median_s": {
                    "train_predictor": statistics.median(train_s),
                    "table1_protocol": statistics.median(table_s),
                },
                "rows": [
                    {
                        "fault": r["fault"],
                        "trials": r["trials"],
                        "classifier": r["success_rate"],
                        "one_class": r["one_class_success_rate"],
                        "common_threshold": r["threshold_success_rate"],
                    }
                    for r in last["rows"]
                ],
                "predictor": last["predictor"],
                "machine": {
                    "cpus": os.cpu_count(),
                    "python": platform.python_version(),
                    "load_average_1min": os.getloadavg()[0],
                },
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
