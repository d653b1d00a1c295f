"""Stiction from OP and PV: each method alone and the combined verdict, real and simulated loops.

Usage: python benchmarks/bench_loops.py [--data DIR] [--per-case 10] [--seed 0] [--no-lolo]
                                        [--fleet N] [--table FILE]

1. The 80 real plant records of ``../shared/data/stictiongpt-plant`` (labelled stiction or
   not), per file and per loop (a loop is called stiction when more than half of its files
   are): each published method alone at its own thresholds (Horch's cross-correlation test
   and its level variant, He's curve fit, Choudhury's bicoherence test, the Hammerstein
   fit's likelihood-ratio test) and the combined verdict, with the thresholds shipped
   (chosen on these records, so scored optimistically) and scored leave-one-loop-out (each
   loop judged with thresholds tuned on the other loops only). "cannot tell" counts as not
   stiction; how many there were is listed.
2. Simulated loops (``valvewatch.loops.simulated_cases``: the closed-loop simulator with
   Choudhury's or He's sticking valve, S 1..10 %, J 0..S; healthy valves under aggressive
   tuning or an outside oscillation; flow, pressure, level and temperature loops), the
   issue's targets: stiction found in at least 95 % of loops with S >= 2 %, at most 5 % of
   the healthy oscillating loops called stiction, S within 1 % of span for S 2..10 % (and,
   in the JSON, how often the interval of S holds the true S).
3. Speed: CPU time of one check (read and judge) per record (after one warm-up check that
   loads the compiled kernels), and with ``--fleet N`` the wall time of N real records
   checked by two worker processes, with the CPU time the checks took (on a machine
   shared with other work the wall time is inflated; half the CPU time is what two free
   cores would take).

Prints one JSON object (the seed, the machine's load average, every figure); the table
(markdown) goes to stderr, or to ``--table FILE``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from valvewatch.data import read_loop
from valvewatch.loops import (
    STICTION,
    Thresholds,
    balanced_accuracy,
    check_loop,
    leave_one_loop_out,
    simulated_case,
    simulated_cases,
)

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "stictiongpt-plant"
METHODS = ("horch", "he_curve_fit", "bicoherence", "hammerstein")


def _scores(called: list[bool], labels: list[bool], loops: list[str]) -> dict[str, object]:
    per_loop: dict[str, list[bool]] = {}
    truth: dict[str, bool] = {}
    for c, y, lp in zip(called, labels, loops, strict=True):
        per_loop.setdefault(lp, []).append(c)
        truth[lp] = y
    loop_called = [sum(v) > len(v) / 2 for v in per_loop.values()]
    loop_truth = [truth[lp] for lp in per_loop]
    c, y = np.asarray(called), np.asarray(labels)
    return {
        "file_balanced_accuracy": balanced_accuracy(called, labels),
        "loop_balanced_accuracy": balanced_accuracy(loop_called, loop_truth),
        "stiction_files_called": int(c[y].sum()), "stiction_files": int(y.sum()),
        "other_files_called": int(c[~y].sum()), "other_files": int((~y).sum()),
        "stiction_loops_called": int(np.sum(np.asarray(loop_called)[np.asarray(loop_truth)])),
        "stiction_loops": int(sum(loop_truth)),
        "other_loops_called": int(np.sum(np.asarray(loop_called)[~np.asarray(loop_truth)])),
        "other_loops": int(len(loop_truth) - sum(loop_truth)),
    }  # fmt: skip


def real_records(data: Path, lolo: bool) -> dict[str, object]:
    import pandas as pd

    index = pd.read_csv(data / "index.csv")
    checks, cpu = [], []
    check_loop(read_loop(data / index.file[0]))  # warm-up: load the compiled kernels
    for f in index.file:
        c0 = time.process_time()
        checks.append(check_loop(read_loop(data / f)))
        cpu.append(time.process_time() - c0)
    labels = [lab == "stiction" for lab in index.label]
    loops = list(index.tag)
    rows: dict[str, object] = {}
    for name in METHODS:
        verdicts = [next((m.verdict for m in c.methods if m.name == name), "cannot tell")
                    for c in checks]  # fmt: skip
        rows[name] = {**_scores([v == STICTION for v in verdicts], labels, loops),
                      "cannot_tell": verdicts.count("cannot tell")}  # fmt: skip
    combined = [c.verdict.verdict for c in checks]
    rows["combined (thresholds chosen on these records)"] = {
        **_scores([v == STICTION for v in combined], labels, loops),
        "cannot_tell": combined.count("cannot tell"), "thresholds": vars(Thresholds()),
    }  # fmt: skip
    if lolo:
        verdicts, chosen = leave_one_loop_out(checks, labels, loops)
        rows["combined (leave-one-loop-out)"] = {
            **_scores([v == STICTION for v in verdicts], labels, loops),
            "cannot_tell": verdicts.count("cannot tell"),
            "thresholds_per_left_out_loop": {k: vars(v) for k, v in chosen.items()},
        }  # fmt: skip
    files = [{"file": f, "label": lab, "verdict": c.verdict.verdict,
              "probability": c.verdict.probability, "size_pct": c.size_pct}
             for f, lab, c in zip(index.file, index.label, checks, strict=True)]  # fmt: skip
    return {"methods": rows, "files": files,
            "cpu_s_per_record": {"mean": statistics.mean(cpu), "max": max(cpu)}}  # fmt: skip


def _sim_one(case: object) -> dict[str, object]:
    c0 = time.process_time()
    check = check_loop(simulated_case(case))  # type: ignore[arg-type]
    return {
        "loop_type": case.loop_type, "kind": case.kind, "model": case.model,  # type: ignore[attr-defined]
        "size_pct": case.size_pct, "slip_jump_pct": case.slip_jump_pct,  # type: ignore[attr-defined]
        "seed": case.seed, "oscillating": check.oscillation.present,  # type: ignore[attr-defined]
        "verdict": check.verdict.verdict, "fitted_size_pct": check.size_pct,
        "interval_pct": check.interval_pct,
        "methods": {m.name: m.verdict for m in check.methods},
        "cpu_s": time.process_time() - c0,
    }  # fmt: skip


def _sim_rates(rows: list[dict[str, object]], name: str | None) -> dict[str, object]:
    def called(r: dict[str, object]) -> bool:
        v = r["verdict"] if name is None else r["methods"].get(name)  # type: ignore[attr-defined]
        return v == STICTION

    big = [r for r in rows if r["kind"] == "stiction" and r["size_pct"] >= 2.0]  # type: ignore[operator]
    small = [r for r in rows if r["kind"] == "stiction" and r["size_pct"] < 2.0]  # type: ignore[operator]
    healthy = [r for r in rows if r["kind"] != "stiction"]
    osc = [r for r in healthy if r["oscillating"]]
    out: dict[str, object] = {
        "found_size_2_10": _share(big, called),
        "found_size_1_2": _share(small, called),
        "healthy_called": _share(healthy, called),
        "healthy_oscillating_called": _share(osc, called),
    }
    if name is None:
        err = [abs(r["fitted_size_pct"] - r["size_pct"]) for r in big  # type: ignore[operator]
               if r["fitted_size_pct"] is not None]  # fmt: skip
        out["size_within_1pct"] = {
            "n": len(err),
            "share": float(np.mean(np.asarray(err) <= 1.0)) if err else None,
            "median_abs_error_pct": float(np.median(err)) if err else None,
        }
        held = [r["interval_pct"][0] <= r["size_pct"] <= r["interval_pct"][1]  # type: ignore[index,operator]
                for r in big if r["interval_pct"] is not None]  # fmt: skip
        out["interval_holds_size"] = {
            "n": len(held), "share": float(np.mean(held)) if held else None,
        }  # fmt: skip
    return out


def _share(rows: list[dict[str, object]], pred: object) -> dict[str, object]:
    k = sum(1 for r in rows if pred(r))  # type: ignore[operator]
    return {"n": len(rows), "called": k, "share": k / len(rows) if rows else None}


def simulated(per_case: int, seed: int) -> dict[str, object]:
    check_loop(simulated_case(simulated_cases(1, rng=seed)[0]))  # warm-up
    rows = [_sim_one(c) for c in simulated_cases(per_case, rng=seed)]
    by_type = {lt: _sim_rates([r for r in rows if r["loop_type"] == lt], None)
               for lt in dict.fromkeys(r["loop_type"] for r in rows)}  # fmt: skip
    return {
        "seed": seed, "per_case": per_case, "loops": len(rows),
        "combined": _sim_rates(rows, None),
        "methods": {m: _sim_rates(rows, m) for m in METHODS},
        "combined_by_loop_type": by_type,
        "cpu_s_per_record": {"mean": statistics.mean(float(r["cpu_s"]) for r in rows),
                             "max": max(float(r["cpu_s"]) for r in rows)},
        "loops_detail": rows,
    }  # fmt: skip


def _fleet_one(path: str) -> tuple[str, float]:
    c0 = time.process_time()
    verdict = check_loop(read_loop(path)).verdict.verdict
    return verdict, time.process_time() - c0


def fleet(data: Path, n: int) -> dict[str, object]:
    import multiprocessing as mp

    import pandas as pd

    files = [str(data / f) for f in pd.read_csv(data / "index.csv").file]
    work = [files[i % len(files)] for i in range(n)]
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        pool.map(_fleet_one, files[:2])  # warm-up: import and load the compiled kernels
        w0 = time.perf_counter()
        done = pool.map(_fleet_one, work, chunksize=8)
        wall = time.perf_counter() - w0
    cpu = sum(c for _, c in done)
    # on two free cores the wall time would be about half the CPU time the checks took
    return {"records": n, "workers": 2, "wall_s": wall, "cpu_s": cpu,
            "cpu_s_per_record": cpu / n, "wall_s_on_two_free_cores": cpu / 2,
            "verdicts": dict(Counter(v for v, _ in done))}  # fmt: skip


def _pct(x: object) -> str:
    return "-" if x is None else f"{100 * float(x):.0f} %"  # type: ignore[arg-type]


def table(out: dict[str, object]) -> str:
    lines = ["| method | per file | per loop | stiction files | other files | cannot tell |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    real = out.get("real")
    if isinstance(real, dict):
        for name, r in real["methods"].items():
            lines.append(
                f"| {name} | {r['file_balanced_accuracy']:.2f} | {r['loop_balanced_accuracy']:.2f}"
                f" | {r['stiction_files_called']} of {r['stiction_files']}"
                f" | {r['other_files_called']} of {r['other_files']} | {r['cannot_tell']} |"
            )
    sim = out.get("simulated")
    if isinstance(sim, dict):
        lines += [
            "",
            "| simulated | S >= 2 % found | S 1..2 % found | healthy called "
            "| healthy oscillating called | S within 1 % |",
            "|---|---|---|---|---|---|",
        ]
        for name, r in [
            ("combined", sim["combined"]),
            *sim["methods"].items(),
            *((f"combined, {k}", v) for k, v in sim["combined_by_loop_type"].items()),
        ]:
            w = r.get("size_within_1pct", {}) or {}
            lines.append(
                f"| {name} | {_pct(r['found_size_2_10']['share'])} | "
                f"{_pct(r['found_size_1_2']['share'])} | {_pct(r['healthy_called']['share'])} | "
                f"{_pct(r['healthy_oscillating_called']['share'])} | {_pct(w.get('share'))} |"
            )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--per-case", type=int, default=10, help="simulated loops per type and kind")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-lolo", action="store_true", help="skip the leave-one-loop-out score")
    ap.add_argument("--fleet", type=int, default=0, help="time N records on two processes")
    ap.add_argument("--table", type=Path, help="write the markdown table here (not stderr)")
    a = ap.parse_args()
    out: dict[str, object] = {"load_average": os.getloadavg(), "seed": a.seed}
    if (a.data / "index.csv").is_file():
        out["real"] = real_records(a.data, not a.no_lolo)
    else:
        out["real"] = f"no {a.data / 'index.csv'}: the real records were not scored"
    if a.per_case > 0:
        out["simulated"] = simulated(a.per_case, a.seed)
    if a.fleet > 0 and (a.data / "index.csv").is_file():
        out["fleet"] = fleet(a.data, a.fleet)
    out["load_average_after"] = os.getloadavg()
    text = table(out)
    if a.table:
        a.table.write_text(text + "\n")
    else:
        print(text, file=sys.stderr)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
