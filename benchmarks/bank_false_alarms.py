"""A residual bank's overall false-alarm rate on fresh healthy DAMADICS records.

Usage: python benchmarks/bank_false_alarms.py [--seed 0] [--records 25] [--samples 4000]
    [--rate 0.01]

Simulates a healthy A3 record (DGen's test signals, 1 s, 3000 samples, noise seed
``seed``), trains the bank ``--residual X=CV,P1,P2 --residual F=X,P1,P2`` from it with
``valvewatch train`` (orders na=2 nb=2 nk=0, 4 sigmoid units, two lags of each extra
input), then runs ``valvewatch detect`` on ``--records`` fresh healthy records of
``--samples`` samples each (noise seeds ``seed + 1000 + i``) on consecutive windows.
Prints one JSON object: the windows, the faulty ones overall and per residual, the rates
with 95 % Wilson intervals, against the stated rate and each member's share.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import tempfile
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from valvewatch.cli import main as cli
from valvewatch.evaluation.damadics._record import dgen_record


def _write(path: Path, n: int, seed: int) -> Path:
    r = dgen_record(n, rng=seed)
    cols = np.column_stack([r.time_s, r.cv, r.x, r.flow, r.p1, r.p2])
    np.savetxt(path, cols, delimiter=",", header="t_s,CV,X,F,P1,P2", comments="", fmt="%.7g")
    return path


def _wilson(k: int, n: int) -> list[float]:
    z = 1.959964
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [max(0.0, c - h), min(1.0, c + h)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--records", type=int, default=25)
    ap.add_argument("--samples", type=int, default=4000)
    ap.add_argument("--rate", type=float, default=0.01)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        train = _write(Path(d) / "healthy.csv", 3000, a.seed)
        bank = Path(d) / "bank.json"
        argv = ["train", str(train), "--out", str(bank), "--time-col", "t_s",
                "--residual", "X=CV,P1,P2", "--residual", "F=X,P1,P2", "--na", "2",
                "--nb", "2", "--nk", "0", "--n-du", "0", "--sigmoids", "4",
                "--extra-input-lags", "2", "--seed", str(a.seed), "-q",
                "--false-alarm-rate", str(a.rate)]  # fmt: skip
        with contextlib.redirect_stdout(io.StringIO()):
            assert cli(argv) == 0
        n = k = 0
        per: dict[str, int] = {}
        for i in range(a.records):
            rec = _write(Path(d) / f"fresh{i}.csv", a.samples, a.seed + 1000 + i)
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                assert cli(["detect", str(bank), str(rec), "--json", "-q"]) == 0
            s = json.loads(buf.getvalue())["summary"]
            n += s["windows"]
            k += s["faulty"]
            for r in s["residuals"]:
                per[r["name"]] = per.get(r["name"], 0) + r["faulty_windows"]
    print(
        json.dumps(
            {
                "seed": a.seed,
                "records": a.records,
                "samples_each": a.samples,
                "false_alarm_rate": a.rate,
                "false_alarm_rate_each": a.rate / 2,
                "windows": n,
                "faulty": k,
                "rate": k / n,
                "rate_95": _wilson(k, n),
                "per_residual": {
                    m: {"faulty": c, "rate": c / n, "rate_95": _wilson(c, n)}
                    for m, c in per.items()
                },
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
