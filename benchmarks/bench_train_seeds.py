"""Time of the README's ``train`` over training seeds; prints one JSON object.

Usage: python benchmarks/bench_train_seeds.py [--seeds 0-10] [--samples 3000]

For every seed S: ``valvewatch simulate --out healthy.csv --samples 3000 --noise-std 0.002
--seed S`` then ``valvewatch train healthy.csv --out valve.json`` (default flags), one at a
time in this process (the kernels are compiled, or loaded from numba's cache, by a first
short fit that is not timed). Each row has the wall-clock and the CPU time of the ``train``
command (``cpu_s``: user + system of this process, all threads; on a shared machine the
wall-clock time grows with the load, the CPU time much less), the orders and size chosen,
the LM fits made, the time split that ``fit`` records (``fit_seconds``: order search,
analysis, sweep, final fits, total) and the detector's threshold. The summary gives the
median and the largest of both times.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import simulate


def seeds_arg(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return out


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run(*argv: str) -> None:
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        status = main(["-q", *argv])
    if status != 0:
        raise RuntimeError(f"valvewatch {' '.join(argv)} exited {status}: {err.getvalue()}")


def row(seed: int, d: Path, samples: int) -> dict[str, Any]:
    data, model = d / f"healthy{seed}.csv", d / f"valve{seed}.json"
    run("simulate", "--out", str(data), "--samples", str(samples), "--noise-std", "0.002",
        "--seed", str(seed))  # fmt: skip
    t0, c0 = time.perf_counter(), cpu_s()
    run("train", str(data), "--out", str(model))
    wall, cpu = time.perf_counter() - t0, cpu_s() - c0
    doc = json.loads(model.read_text())
    tr, o = doc["training"], doc["orders"]
    secs = tr.get("seconds") or {}
    search = tr.get("order_search") or []
    return {
        "seed": seed,
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "orders": [o["na"], o["nb"], o["nk"], o["n_du"]],
        "n_sigmoids": doc["n_sigmoids"],
        "n_members": tr.get("n_members"),
        "n_lm_fits": tr.get("n_lm_fits"),
        "order_search_s": round(sum(float(t.get("seconds", 0.0)) for t in search), 2),
        "fit_seconds": {
            k: round(float(v), 2) for k, v in secs.items() if isinstance(v, int | float)
        },
        "lm_fits": len(secs.get("lm_fits") or []),
        "threshold": (doc.get("detector") or {}).get("threshold"),
        "validation_fit_pct": tr.get("validation_fit_pct"),
    }


def main_() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-10"))
    p.add_argument("--samples", type=int, default=3000)
    a = p.parse_args()
    g = np.random.default_rng(0)
    u = band_limited_uniform(600, rng=g)
    NarxPredictor(n_sigmoids=2, n_starts=1, rng=0).fit(u, simulate(u, rng=g))  # load kernels
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for s in a.seeds:
            rows.append(row(s, Path(tmp), a.samples))
            print(json.dumps(rows[-1]), file=sys.stderr)
    walls, cpus = [r["wall_s"] for r in rows], [r["cpu_s"] for r in rows]
    print(
        json.dumps(
            {
                "command": "python benchmarks/bench_train_seeds.py " + " ".join(sys.argv[1:]),
                "rows": rows,
                "wall_s": {"median": statistics.median(walls), "max": max(walls)},
                "cpu_s": {"median": statistics.median(cpus), "max": max(cpus)},
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main_()
