"""Peak resident memory of ``valvewatch detect --json`` on a long record.

Builds the record with the command line, as a user would: a model trained on a short
record (``simulate --samples 3000 --noise-std 0.002 --seed 1``, then ``train``), and a
long Parquet record (``simulate --samples N --noise-std 0.002 --seed 1``). Then runs
``valvewatch detect MODEL RECORD --json`` in a process of its own, started by a small
measuring process whose only child it is, and reads the child's peak resident set
(``getrusage(RUSAGE_CHILDREN)``) and CPU time. Prints one JSON object: the samples, the
input's size (input and position in float64), the peak RSS, the CPU and wall times, the
target (twice the input's size plus 200 MiB), whether the peak meets it, and the SHA-256
of the JSON that ``detect`` printed (equal digests: the same verdicts, bit for bit).

The default of 2 M samples runs in about a minute; ``--samples 20000000`` (the
per-record maximum) gives the full figure and needs a few minutes and some 3 GB of
memory to build the record.

Usage: python benchmarks/bench_detect_memory.py [--samples 2000000] [--keep DIR]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
MIB = 2**20


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def _valvewatch(*args: str, cwd: Path, stdout: object = subprocess.DEVNULL) -> None:
    subprocess.run(
        [sys.executable, "-m", "valvewatch", *args],
        cwd=cwd,
        env=_env(),
        check=True,
        stdout=stdout,  # type: ignore[arg-type]
        stderr=subprocess.DEVNULL,
    )


def _measure(argv: list[str]) -> None:
    """The measuring process: run ``argv`` as its only child and print its rusage."""
    t0 = time.perf_counter()
    rc = subprocess.run(argv, check=False).returncode
    wall = time.perf_counter() - t0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(json.dumps({"rc": rc, "maxrss_kib": ru.ru_maxrss, "cpu_s": ru.ru_utime + ru.ru_stime,
                      "wall_s": wall}), file=sys.stderr)  # fmt: skip


def _detect(work: Path) -> dict[str, float]:
    out = work / "detect.json"
    cmd = [sys.executable, "-m", "valvewatch", "-q", "detect", "valve.json", "big.parquet"]
    cmd.append("--json")
    with out.open("wb") as f:
        run = subprocess.run(
            [sys.executable, __file__, "--measure", "--", *cmd],
            cwd=work, env=_env(), check=True, stdout=f, stderr=subprocess.PIPE,
        )  # fmt: skip
    got = json.loads(run.stderr.decode().strip().splitlines()[-1])
    if got["rc"] != 0:
        raise SystemExit(f"detect exited with status {got['rc']}")
    got["sha256"] = hashlib.sha256(out.read_bytes()).hexdigest()
    return got


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--measure":
        _measure(sys.argv[3:])
        return
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=2_000_000, help="samples of the long record")
    p.add_argument("--keep", type=Path, default=None, help="build the files in DIR and keep them")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        common = ("--noise-std", "0.002", "--seed", "1")
        _valvewatch("simulate", "--out", "h.csv", "--samples", "3000", *common, "--force", cwd=work)
        _valvewatch("train", "h.csv", "--out", "valve.json", "--force", cwd=work)
        n = str(args.samples)
        big = ("--out", "big.parquet", "--samples", n, *common, "--force")
        _valvewatch("simulate", *big, cwd=work)
        got = _detect(work)
    input_mib = 2 * 8 * args.samples / MIB
    peak = got["maxrss_kib"] / 1024
    target = 2 * input_mib + 200
    print(json.dumps({
        "samples": args.samples, "input_mib": round(input_mib, 1),
        "peak_rss_mib": round(peak, 1), "cpu_s": round(got["cpu_s"], 2),
        "wall_s": round(got["wall_s"], 2), "target_mib": round(target, 1),
        "meets_target": peak <= target, "detect_json_sha256": got["sha256"],
    }))  # fmt: skip


if __name__ == "__main__":
    main()
