"""Run the commands that README.md, docs/model.md and docs/real-data.md quote; print their output.

Usage: python benchmarks/doc_numbers.py [--damadics DIR] [--only NAME ...] [--list]

Prints one JSON object ``{"runs": [{"name", "doc", "command", "status", "stdout", "stderr",
"seconds"}, ...], "python": {...}}``: every command as the page shows it, run in one
temporary folder in the order the pages give, with its exit status and what it printed. The
numbers those pages quote are copied from this output, never typed: rerun the script after a
change that moves them and update the pages from it.

``--damadics DIR`` is the folder of the DAMADICS one-hour record
(``OneHourTestData_ExampleII.mat`` and ``.csv``; default ``../shared/data/damadics-lublin-onehour``
beside the checkout). Without it the DAMADICS runs are skipped, saying so.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from valvewatch.cli import main

HERE = Path(__file__).resolve()
DEFAULT_DAMADICS = HERE.parents[1] / ".." / "shared" / "data" / "damadics-lublin-onehour"
OPTS = "--time-col 0 --input-col 5 --output-col 6 --input-range 0,100 --output-range 0,100"
O2 = "--time-col t_s --input-col CV --output-col X --input-range 0,100 --output-range 0,100"
CSV_OPTS = (
    "--input-col LC74_20CV_pct --output-col LC74_20X_pct --time-col t_s --input-range 0,100 "
    "--output-range 0,100"
)

#: (name, page, command); ``{mat}`` / ``{csv}`` are the DAMADICS files.
COMMANDS: list[tuple[str, str, str]] = [
    ("demo", "README.md", "valvewatch demo"),
    ("reproduce-table1", "README.md", "valvewatch reproduce table1 --trials 1000 --seed 0"),
    ("reproduce-fig5", "README.md", "valvewatch reproduce fig5 --out fig5.png"),
    ("use-simulate-healthy", "README.md",
     "valvewatch simulate --out healthy.csv --samples 3000 --noise-std 0.002 --seed 1"),
    ("use-simulate-sticky", "README.md",
     "valvewatch simulate --out sticky.csv --samples 3000 --noise-std 0.002 --friction 0.10 "
     "--seed 2"),
    ("use-train", "README.md docs/model.md", "valvewatch train healthy.csv --out valve.json"),
    ("use-detect", "README.md", "valvewatch detect valve.json sticky.csv"),
    ("cl-simulate-train", "docs/model.md",
     "valvewatch simulate --out train.csv --samples 3000 --noise-std 0.002 --seed 1"),
    ("cl-simulate-val", "docs/model.md",
     "valvewatch simulate --out val.csv --samples 3000 --noise-std 0.002 --seed 2"),
    ("cl-simulate-test", "docs/model.md",
     "valvewatch simulate --out test.csv --samples 3000 --noise-std 0.002 --seed 3"),
    ("cl-train", "docs/model.md",
     "valvewatch train train.csv --validation val.csv --out valve2.json"),
    ("cl-predict", "docs/model.md",
     "valvewatch predict valve2.json test.csv --out test-pred.csv"),
    ("cl-predict-one-step", "docs/model.md",
     "valvewatch predict valve2.json test.csv --out one-step.csv --mode one-step"),
    ("csv-train", "docs/model.md",
     f"valvewatch train {{csv}} --out plant.json {CSV_OPTS} --end 1800 --na 2 --nb 3 --nk 0"),
    ("csv-predict", "docs/model.md",
     "valvewatch predict plant.json {csv} --out plant-pred.csv --start 1800"),
    ("csv-detect", "docs/model.md", "valvewatch detect plant.json {csv} --start 1800"),
    ("csv-model-info", "docs/model.md", "valvewatch model-info plant.json"),
    ("mat-default-train", "docs/model.md",
     f"valvewatch train {{mat}} --end 1800 --out lublin-default.json {OPTS}"),
    ("mat-default-predict", "docs/model.md",
     f"valvewatch predict lublin-default.json {{mat}} --start 1800 {OPTS} "
     "--out lublin-default-pred.csv"),
    ("mat-default-detect", "docs/model.md",
     f"valvewatch detect lublin-default.json {{mat}} --start 1800 {OPTS}"),
    ("mat-inspect", "docs/real-data.md", f"valvewatch inspect {{mat}} {OPTS} --end 1800"),
    ("mat-train", "docs/real-data.md",
     f"valvewatch train {{mat}} --end 1800 --out lublin.json {OPTS} --na 1 --nb 4 --nk 0"),
    ("mat-predict", "docs/real-data.md",
     f"valvewatch predict lublin.json {{mat}} --start 1800 {OPTS} --out lublin-pred.csv"),
    ("mat-detect", "docs/real-data.md",
     f"valvewatch detect lublin.json {{mat}} --start 1800 {OPTS}"),
    ("mat-detect-bias", "docs/real-data.md",
     f"valvewatch detect lublin.json lublin-bias.csv --start 1800 {O2}"),
    ("mat-detect-sticky", "docs/real-data.md",
     f"valvewatch detect lublin.json lublin-sticky.csv --start 1800 {O2}"),
]  # fmt: skip


def run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse's --help and usage errors
            status = int(exc.code or 0)
    return status, out.getvalue(), err.getvalue()


def faulty_copies(mat: Path) -> None:
    """docs/real-data.md's 'What a fault looks like': a +2 % bias and a 2 % sticky stem."""
    import pandas as pd
    from scipy.io import loadmat

    m = loadmat(mat)["OneHourTestData_ExampleII"]
    t, cv, x = m[0], m[5], m[6]
    late = t >= 2700
    pd.DataFrame({"t_s": t, "CV": cv, "X": np.where(late, x + 2.0, x)}).to_csv(
        "lublin-bias.csv", index=False
    )
    sticky = x.copy()
    for k in np.flatnonzero(late):
        sticky[k] = min(max(sticky[k - 1], x[k] - 2.0), x[k] + 2.0)
    pd.DataFrame({"t_s": t, "CV": cv, "X": sticky}).to_csv("lublin-sticky.csv", index=False)


def readme_python() -> dict[str, Any]:
    """README.md's Python example, as printed there."""
    from valvewatch.detection import calibrate_one_class_rule, detect
    from valvewatch.excitation import band_limited_uniform
    from valvewatch.model import NarxPredictor
    from valvewatch.valve import FaultSpec, simulate

    rng = np.random.default_rng(0)
    u_train, u_cal, u_test = (band_limited_uniform(3000, rng=rng) for _ in range(3))
    model = NarxPredictor(rng=0).fit(u_train, simulate(u_train, noise_std=0.002, rng=rng))
    rule = calibrate_one_class_rule(
        model, u_cal, simulate(u_cal, noise_std=0.002, rng=rng), false_alarm_rate=0.01
    )
    y_sticky = simulate(u_test, faults=[FaultSpec("friction", 0.10)], noise_std=0.002, rng=rng)
    result = detect(model, u_test, y_sticky, rule)
    return {"printed": f"{result.faulty.mean():.0%} of windows faulty"}


def model_python() -> dict[str, Any]:
    """docs/model.md's Python API example, as printed there."""
    from valvewatch.excitation import band_limited_uniform
    from valvewatch.model import NarxPredictor
    from valvewatch.valve import simulate

    def record(seed: int, n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
        g = np.random.default_rng(seed)
        u = band_limited_uniform(n, rng=g)
        return u, simulate(u, dt=0.1, noise_std=0.002, rng=g)

    (u, y), (uv, yv), (ut, yt) = record(1), record(2), record(3)
    model = NarxPredictor(rng=0).fit(u, y, uv, yv)
    return {"print(model)": repr(model), "score": model.score(ut, yt)}


def main_() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--damadics", type=Path, default=DEFAULT_DAMADICS)
    p.add_argument("--only", nargs="*", default=None, metavar="NAME")
    p.add_argument("--list", action="store_true", help="list the commands and exit")
    a = p.parse_args()
    if a.list:
        for name, doc, cmd in COMMANDS:
            print(f"{name:22} {doc:24} {cmd}")
        return
    mat = a.damadics / "OneHourTestData_ExampleII.mat"
    csv = mat.with_suffix(".csv")
    have = mat.is_file() and csv.is_file()
    runs, t_all = [], time.perf_counter()
    home = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        try:
            if have:
                faulty_copies(mat)
            for name, doc, cmd in COMMANDS:
                if a.only is not None and name not in a.only:
                    continue
                if ("{mat}" in cmd or "{csv}" in cmd) and not have:
                    runs.append({"name": name, "doc": doc, "command": cmd, "status": None,
                                 "skipped": f"no DAMADICS record in {a.damadics}"})  # fmt: skip
                    continue
                line = cmd.format(mat=mat.name, csv=csv.name)
                argv = shlex.split(cmd.format(mat=mat, csv=csv))[1:]
                t0 = time.perf_counter()
                status, out, err = run(argv)
                row = {"name": name, "doc": doc, "command": line, "status": status,
                       "stdout": out, "stderr": err,
                       "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
                runs.append(row)
                print(f"{name}: exit {status}, {row['seconds']} s", file=sys.stderr)
            python = {}
            if a.only is None or "python" in a.only:
                python = {"README.md": readme_python(), "docs/model.md": model_python()}
        finally:
            os.chdir(home)
    print(
        json.dumps(
            {"runs": runs, "python": python, "seconds": round(time.perf_counter() - t_all, 1)},
            indent=1,
        )
    )


if __name__ == "__main__":
    main_()
