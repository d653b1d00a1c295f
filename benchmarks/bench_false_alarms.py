"""False alarms of the one-class rule that ``train`` stores, on fresh healthy data.

Usage: python benchmarks/bench_false_alarms.py [--seeds 0-10] [--fresh-seed 1000]
       [--fresh-samples 32000] [--faults] [--damadics PATH] [--train-opt=--OPTION ...]

Prints one JSON object.

* ``readme``: the README flow for every training seed S: ``simulate --out healthy.csv
  --samples 3000 --noise-std 0.002 --seed S``, ``train healthy.csv --out valve.json``
  (default flags), then ``detect valve.json fresh.csv --json`` on one fresh healthy record
  (``simulate --samples 32000 --noise-std 0.002 --seed FRESH``: 200 windows of 160 samples).
  Each row: the threshold and how it was calibrated, the faulty windows and their fraction,
  and the wall-clock and CPU time of the ``train`` command (``train_s``, ``train_cpu_s``).
  With ``--faults`` each row also has the fraction of windows flagged on the same fresh
  input with a fault present from the start (friction 5 -> 5.5 %, 6 % and 10 %, input
  offsets -0.5, -1, -2, -5 and -8 kPa): the detection power the threshold leaves. The
  faulty positions are clipped to 0..1 (at a travel stop the noise would leave the range
  that ``detect`` accepts).
  ``oracle_detection_pct`` is the same with the threshold that flags exactly 1 % of the
  fresh healthy record (its 99th percentile, known only in hindsight): the power that a
  rule of exactly 1 % false alarms could have for that network.
* ``damadics``: the DAMADICS hour (``--damadics``, the MATLAB file of the DABLib example),
  trained on the first 30 minutes with the default flags and with the worked example's orders
  (``--na 1 --nb 4 --nk 0``), detected on the last 30 minutes (11 healthy windows).

``--train-opt`` passes extra options to every ``train`` (for example
``--train-opt=--false-alarm-rate --train-opt=0.01``).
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
import pandas as pd

from valvewatch.cli import main

HERE = Path(__file__).resolve()
DEFAULT_DAMADICS = (
    HERE.parents[1] / ".." / "shared" / "data" / "damadics-lublin-onehour"
    / "OneHourTestData_ExampleII.mat"
)  # fmt: skip
DAMADICS_OPTS = ["--time-col", "0", "--input-col", "5", "--output-col", "6", "--input-range",
                 "0,100", "--output-range", "0,100"]  # fmt: skip
FAULTS = {
    "friction 5 -> 5.5 %": ["--friction", "0.055"],
    "friction 5 -> 6 %": ["--friction", "0.06"],
    "friction 5 -> 10 %": ["--friction", "0.10"],
    "-1 kPa offset": ["--pressure-offset-kpa", "-1"],
    "-0.5 kPa offset": ["--pressure-offset-kpa", "-0.5"],
    "-2 kPa offset": ["--pressure-offset-kpa", "-2"],
    "-5 kPa offset": ["--pressure-offset-kpa", "-5"],
    "-8 kPa offset": ["--pressure-offset-kpa", "-8"],
}


def seeds_arg(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def cpu_s() -> float:
    """User + system time of this process (all threads), s."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run(*argv: str) -> str:
    """``valvewatch -q ARGV``; its stdout (raises if the exit status is not 0)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["-q", *argv])
    if status != 0:
        raise RuntimeError(f"valvewatch {' '.join(argv)} exited {status}")
    return buf.getvalue()


def clip_position(path: Path) -> None:
    """Clip the noisy position to 0..1 (the large offsets park the stem at a travel stop,
    where the measurement noise would take it outside the range that ``detect`` accepts)."""
    df = pd.read_csv(path)
    df["position"] = df["position"].clip(0.0, 1.0)
    df.to_csv(path, index=False)


def detect_summary(model: Path, data: Path, *opts: str) -> dict[str, Any]:
    d = json.loads(run("detect", str(model), str(data), "--json", *opts))
    s = d["summary"]
    energies = [w["energy_residual"] for w in d["windows"]]
    return {"windows": s["windows"], "faulty": s["faulty"], "energies": energies}


def detector_of(model: Path) -> dict[str, Any]:
    d = json.loads(model.read_text()).get("detector") or {}
    keep = ("rule", "statistic", "method", "threshold", "false_alarm_rate", "confidence")
    out = {k: d.get(k) for k in keep if k in d}
    # how the tolerance threshold was made: the held-out residual's variance and its bound,
    # the effective samples, the threshold of each reference fit alone
    parts = ("residual_variance", "residual_variance_ucb", "effective_samples",
             "held_out_samples", "reference_thresholds")  # fmt: skip
    details = {k: d[k] for k in parts if k in d}
    if details:
        out["details"] = details
    return out


def alternatives(
    row: dict[str, Any], healthy: np.ndarray, faulty: dict[str, np.ndarray]
) -> dict[str, Any]:
    """Other thresholds from the same reference fits, scored on the same fresh windows.

    ``median_reference`` / ``second_reference`` / ``largest_reference``: the median, the
    second largest and the largest of the thresholds of each reference fit alone (the
    rule's threshold is the quantile of their mixture). Each with the false alarms on the
    fresh healthy record and the detection of each fault: could a threshold made from
    the same training data be lower and still hold the rate?
    """
    refs = sorted((row.get("details") or {}).get("reference_thresholds") or [])
    if not refs:
        return {}
    cands = {
        "median_reference": float(np.median(refs)),
        "second_reference": refs[-2] if len(refs) > 1 else refs[-1],
        "largest_reference": refs[-1],
    }
    return {
        k: {
            "threshold": t,
            "false_alarm_pct": round(100 * float(np.mean(healthy > t)), 2),
            "detection_pct": {n: round(100 * float(np.mean(e > t)), 2) for n, e in faulty.items()},
        }
        for k, t in cands.items()
    }


def readme_flow(
    seeds: list[int], fresh_seed: int, fresh_samples: int, faults: bool, train_opts: list[str]
) -> dict[str, Any]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        fresh = d / "fresh.csv"
        base = ["--samples", str(fresh_samples), "--noise-std", "0.002", "--seed", str(fresh_seed)]
        run("simulate", "--out", str(fresh), *base)
        faulty = {}
        if faults:
            for name, opts in FAULTS.items():
                faulty[name] = d / f"fault{len(faulty)}.csv"
                run("simulate", "--out", str(faulty[name]), *base, *opts)
                clip_position(faulty[name])
        for s in seeds:
            healthy, model = d / f"healthy{s}.csv", d / f"valve{s}.json"
            run("simulate", "--out", str(healthy), "--samples", "3000", "--noise-std", "0.002",
                "--seed", str(s))  # fmt: skip
            t0, c0 = time.perf_counter(), cpu_s()
            run("train", str(healthy), "--out", str(model), *train_opts)
            train_s, train_cpu_s = time.perf_counter() - t0, cpu_s() - c0
            res = detect_summary(model, fresh)
            row: dict[str, Any] = {
                "seed": s,
                **detector_of(model),
                "fresh_windows": res["windows"],
                "false_alarms": res["faulty"],
                "false_alarm_pct": round(100 * res["faulty"] / res["windows"], 2),
                "train_s": round(train_s, 2),
                "train_cpu_s": round(train_cpu_s, 2),
            }
            if faults:
                # the oracle: the threshold that flags exactly 1 % of this fresh healthy
                # record (known only in hindsight), for the power a 1 % rule could have
                e_h = np.sort(res["energies"])
                oracle = float(e_h[int(np.ceil(0.99 * e_h.size)) - 1])
                row["oracle_threshold"] = oracle
                row["detection_pct"], row["oracle_detection_pct"] = {}, {}
                fault_e = {}
                for name, path in faulty.items():
                    r = detect_summary(model, path)
                    row["detection_pct"][name] = round(100 * r["faulty"] / r["windows"], 2)
                    e = fault_e[name] = np.asarray(r["energies"])
                    row["oracle_detection_pct"][name] = round(100 * float(np.mean(e > oracle)), 2)
                row["alternatives"] = alternatives(row, e_h, fault_e)
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
    pcts = [r["false_alarm_pct"] for r in rows]
    out: dict[str, Any] = {
        "rows": rows,
        "false_alarm_pct": {
            "min": min(pcts),
            "median": statistics.median(pcts),
            "max": max(pcts),
            "seeds_above_2pct": [r["seed"] for r in rows if r["false_alarm_pct"] > 2.0],
        },
    }
    if faults:
        out["detection_pct_median"] = {
            name: statistics.median(r["detection_pct"][name] for r in rows) for name in FAULTS
        }
        out["detection_pct_min"] = {
            name: min(r["detection_pct"][name] for r in rows) for name in FAULTS
        }
        out["oracle_detection_pct_median"] = {
            name: statistics.median(r["oracle_detection_pct"][name] for r in rows)
            for name in FAULTS
        }
        out["oracle_detection_pct_min"] = {
            name: min(r["oracle_detection_pct"][name] for r in rows) for name in FAULTS
        }
    return out


def damadics(path: Path, train_opts: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {"file": path.name}
    configs = {"default flags": [], "worked example (--na 1 --nb 4 --nk 0)": ["--na", "1", "--nb",
               "4", "--nk", "0"]}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, flags) in enumerate(configs.items()):
            model = Path(tmp) / f"lublin{i}.json"
            run("train", str(path), "--end", "1800", "--out", str(model), *DAMADICS_OPTS, *flags,
                *train_opts)  # fmt: skip
            res = detect_summary(model, path, "--start", "1800", *DAMADICS_OPTS)
            res.pop("energies")
            out[name] = {**detector_of(model), **res}
    return out


def main_() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-10"))
    p.add_argument("--fresh-seed", type=int, default=1000)
    p.add_argument("--fresh-samples", type=int, default=32000)
    p.add_argument("--faults", action="store_true", help="also detection rates on faulty twins")
    p.add_argument("--damadics", type=Path, default=DEFAULT_DAMADICS)
    p.add_argument("--no-damadics", action="store_true")
    p.add_argument("--train-opt", action="append", default=[], metavar="OPT")
    a = p.parse_args()
    t0 = time.perf_counter()
    result: dict[str, Any] = {
        "command": "python benchmarks/bench_false_alarms.py " + " ".join(sys.argv[1:]),
        "fresh_seed": a.fresh_seed,
        "fresh_samples": a.fresh_samples,
        "readme": readme_flow(a.seeds, a.fresh_seed, a.fresh_samples, a.faults, a.train_opt),
    }
    if not a.no_damadics and a.damadics.exists():
        result["damadics"] = damadics(a.damadics, a.train_opt)
    result["seconds"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main_()
