"""False alarms of ``valvewatch detect`` on fresh healthy closed-loop records, with and
without the model file's ``routine`` section.

For each condition of ``bench_routine_data.py`` (``--conditions``, default ``low``: setpoint
steps every 20-40 minutes) and seed: ``valvewatch train`` on one hour of normal closed-loop
operation (every option at its default), then ``valvewatch detect`` (defaults, ``--json``)
on the fresh healthy records of that benchmark (one hour with another seed and six records
of 10 and 30 minutes that start elsewhere in the operating range, the friction drifted by
-0.5, 0 or +0.5 % of stroke) twice: with the model as ``train`` wrote it (the routine-data
verdicts) and with its ``routine`` section removed (the rule's two verdicts, as before the
section existed). Both through the command line in-process.

Prints one JSON object: per condition and seed, per record, its windows, the faulty ones
with and without the section, and the verdict counts with it; then the false-alarm rates
over all fresh windows (``rule`` / ``routine``), how many of the records of 30 minutes or
less have any faulty window, the share of windows judged, and the CPU time.

Usage: python benchmarks/bench_routine_detect.py [--seeds 0] [--conditions low,dt1]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import resource
import sys
import tempfile
import time
from collections import Counter
from typing import Any

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_routine_data import CONDITIONS, _healthy_tests, _record

from valvewatch.cli import main as cli
from valvewatch.valve import ValveParams


def _run(argv: list[str]) -> str:
    with contextlib.redirect_stdout(io.StringIO()) as out:
        code = cli(argv)
    if code != 0:
        raise RuntimeError(f"{' '.join(argv)}: exit {code}: {out.getvalue()[-400:]}")
    return out.getvalue()


def _csv(rec: Any, folder: str, name: str) -> str:
    path = os.path.join(folder, f"{name}.csv")
    rec.to_frame().to_csv(path, index=False, float_format="%.10g")
    return path


def _detect(model: str, path: str) -> list[dict[str, Any]]:
    return json.loads(_run(["detect", model, path, "--json", "-q"]))["windows"]


def _one(cname: str, seed: int, folder: str) -> dict[str, Any]:
    cond = CONDITIONS[cname]
    train = _record(cond, 1000 * seed + 1, ValveParams(), [], cond.hours)
    model = os.path.join(folder, "model.json")
    _run(["train", _csv(train, folder, "train"), "--out", model, "--force", "-q"])
    with open(model, encoding="utf-8") as fh:
        doc = json.load(fh)
    has_routine = "routine" in doc
    plain = os.path.join(folder, "plain.json")
    doc.pop("routine", None)
    with open(plain, "w", encoding="utf-8") as fh:
        json.dump(doc, fh)
    records = []
    for i, rec in enumerate(_healthy_tests(cond, seed)):
        path = _csv(rec, folder, f"fresh{i}")
        with_section, without = _detect(model, path), _detect(plain, path)
        records.append({
            "minutes": round(rec.n_samples * cond.dt / 60.0, 1),
            "windows": len(with_section),
            "faulty_rule": sum(w["faulty"] for w in without),
            "faulty_routine": sum(w["faulty"] for w in with_section),
            "verdicts_routine": dict(Counter(w["verdict"] for w in with_section)),
        })  # fmt: skip
    return {"condition": cname, "seed": seed, "routine_section": has_routine,
            "records": records}  # fmt: skip


def _rates(runs: list[dict[str, Any]]) -> dict[str, Any]:
    recs = [r for run in runs for r in run["records"]]
    n = sum(r["windows"] for r in recs)
    short = [r for r in recs if r["minutes"] <= 30.0 * CONDITIONS[runs[0]["condition"]].hours]
    return {
        "windows": n,
        "false_alarms_rule_pct": 100.0 * sum(r["faulty_rule"] for r in recs) / n,
        "false_alarms_routine_pct": 100.0 * sum(r["faulty_routine"] for r in recs) / n,
        "short_records": len(short),
        "short_records_alarmed_rule": sum(r["faulty_rule"] > 0 for r in short),
        "short_records_alarmed_routine": sum(r["faulty_routine"] > 0 for r in short),
        "judged_pct": 100.0 * sum(
            r["verdicts_routine"].get("normal", 0) + r["verdicts_routine"].get("faulty", 0)
            for r in recs
        ) / n,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--conditions", default="low")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    t0 = time.time()
    out: dict[str, Any] = {"runs": [], "rates": {}}
    for cname in a.conditions.split(","):
        runs = []
        for seed in seeds:
            with tempfile.TemporaryDirectory() as folder:
                runs.append(_one(cname, seed, folder))
            print(f"{cname} seed {seed} done ({time.time() - t0:.0f} s)", file=sys.stderr)
        out["runs"] += runs
        out["rates"][cname] = _rates(runs)
    ru = resource.getrusage(resource.RUSAGE_SELF)
    out["cpu_s"] = ru.ru_utime + ru.ru_stime
    out["wall_s"] = time.time() - t0
    out["load_average"] = os.getloadavg()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
