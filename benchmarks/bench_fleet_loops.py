"""``fleet loop-check`` on N loop records: wall and CPU time, and a re-run that skips them.

Usage: python benchmarks/bench_fleet_loops.py [--data DIR] [--loops 1000] [--workers 2]

Writes a loop manifest of the 80 labelled plant records of
``../shared/data/stictiongpt-plant`` repeated to N rows (loops ``L0000`` ...) in a
temporary folder, runs :func:`valvewatch.fleet.fleet_loop_check` on ``--workers`` local
processes (the command's path: the executor, receipts, the shared-oscillation pass and
``loops.parquet``), then once more (every loop current: skipped). Prints one JSON
object: the machine's load average before and after, the wall time of each run, the
CPU time of the jobs (each job's worker-process CPU time, summed) and of the calling
process, the verdicts. On a machine shared with other work the wall time is inflated;
the jobs' CPU time over the workers is what free cores would take.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from collections import Counter
from pathlib import Path

import pandas as pd

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "stictiongpt-plant"


def main() -> None:
    from valvewatch.fleet import fleet_loop_check, loop_frame, read_loop_manifest

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--loops", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    files = [str((a.data / f).resolve()) for f in pd.read_csv(a.data / "index.csv").file]
    out: dict[str, object] = {"load_average": os.getloadavg(), "loops": a.loops,
                              "workers": a.workers}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        rows = [f"L{i:04d},{files[i % len(files)]}" for i in range(a.loops)]
        (Path(tmp) / "loops.csv").write_text("loop,path\n" + "\n".join(rows) + "\n")
        c0, w0 = time.process_time(), time.perf_counter()
        manifest = read_loop_manifest(Path(tmp) / "loops.csv")
        run = fleet_loop_check(manifest, Path(tmp) / "res", workers=a.workers)
        wall = time.perf_counter() - w0
        cpu_jobs = sum(o.cpu_seconds for o in run.outcomes)
        frame = loop_frame(run)
        w1 = time.perf_counter()
        again = fleet_loop_check(manifest, Path(tmp) / "res", workers=a.workers)
        out.update(
            wall_s=wall,
            cpu_s_jobs=cpu_jobs,
            cpu_s_per_loop=cpu_jobs / a.loops,
            cpu_s_calling_process=time.process_time() - c0,
            failed=len(run.failed),
            verdicts=dict(Counter(frame["stiction"].dropna())),
            oscillating=int(frame["oscillation"].fillna(False).sum()),
            sharing=int((frame["oscillation_source"] == "shared").sum()),
            rerun_wall_s=time.perf_counter() - w1,
            rerun_skipped=sum(o.state == "skipped" for o in again.outcomes),
        )
    out["load_average_after"] = os.getloadavg()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
