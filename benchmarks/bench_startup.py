"""Start-up cost of the command line: wall and CPU time of short commands in fresh processes.

Each command runs ``--repeats`` times as its own process (``python -m valvewatch ...``,
what the installed ``valvewatch`` script runs), after one untimed run that warms the
file cache and numba's cache; prints one JSON object with every run, the median wall
time and the median CPU time (user + system of the child) per command, the load average
before and after, whether the model has a routine-data section (``detect`` then also
judges every window with the physical model) and the targets: ``detect`` on a 10 000-sample
record <= 0.4 CPU-s (issue 26), ``--help`` <= 0.3 s. The CPU time is what the wall time
would be on an idle machine; on a busy one the wall time also holds the waits for a core.
``--commands detect,"detect --json"`` times only those.

The commands run with Python's bytecode cache on (``PYTHONDONTWRITEBYTECODE`` is
removed from their environment), as an installed package has it: the untimed run
writes the cache, so the timed runs measure the start-up a user sees, not the
compilation of every module (about 0.2-0.3 CPU-s of a ``detect`` without the cache).

Without ``--model`` and ``--record`` it simulates a 20 000-sample training record and a
10 000-sample record and trains a model with 12 sigmoid units (orders 1, 2, 1), the
size ``train`` picks for the simulated valve, which takes a minute or more.

Usage: python benchmarks/bench_startup.py [--repeats 11] [--model M --record R] [--keep DIR]
       [--commands NAME,NAME]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
#: Median CPU seconds (user + system) a command is to stay within.
TARGETS_CPU_S = {"detect": 0.4, "detect --json": 0.4, "--help": 0.3}


def _run(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds of ``python -m valvewatch ARGV`` in a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "valvewatch", *argv], check=True, capture_output=True, env=env
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _prepare(folder: Path, env: dict[str, str]) -> tuple[Path, Path]:
    train, record, model = folder / "train.csv", folder / "record.csv", folder / "model.json"
    for path, n, seed in ((train, 20_000, 1), (record, 10_000, 2)):
        if not path.exists():
            _run(
                ["-q", "simulate", "--out", str(path), "--samples", str(n), "--seed", str(seed)],
                env,
            )
    if not model.exists():
        opts = ["--sigmoids", "12", "--na", "1", "--nb", "2", "--nk", "1", "--n-du", "0"]
        _run(["-q", "train", str(train), "--out", str(model), *opts], env)
    return model, record


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--model", type=Path, help="model file for detect (default: train one)")
    ap.add_argument("--record", type=Path, help="10 000-sample record for detect")
    ap.add_argument("--keep", type=Path, help="folder for the simulated records and model")
    ap.add_argument("--commands", help="comma-separated names of the commands to time")
    a = ap.parse_args()
    env = {
        **{k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"},
        "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]),
    }
    with tempfile.TemporaryDirectory() as tmp:
        folder = a.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        if a.model and a.record:
            model, record = a.model, a.record
        else:
            model, record = _prepare(folder, env)
        commands = {
            "--help": ["--help"],
            "--version": ["--version"],
            "detect": ["-q", "detect", str(model), str(record)],
            "detect --json": ["-q", "detect", str(model), str(record), "--json"],
            "detect --help": ["detect", "--help"],
            "train --help": ["train", "--help"],
            "inspect": ["-q", "inspect", str(record)],
            "model-info": ["-q", "model-info", str(model)],
            "fleet --help": ["fleet", "--help"],
            "monitor --help": ["monitor", "--help"],
        }
        if a.commands:
            wanted = [c.strip() for c in a.commands.split(",")]
            unknown = [c for c in wanted if c not in commands]
            if unknown:
                ap.error(f"--commands: unknown {unknown}; known: {list(commands)}")
            commands = {c: commands[c] for c in wanted}
        out: dict[str, object] = {
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
            "load_average_before": [round(x, 2) for x in os.getloadavg()],
            "repeats": a.repeats,
            "samples": sum(1 for _ in record.open()) - 1,
            "routine_section": "routine" in json.loads(model.read_text()),
            "bytecode_cache": True,
            "targets_cpu_s": {k: v for k, v in TARGETS_CPU_S.items() if k in commands},
        }
        results = {}
        for name, argv in commands.items():
            _run(argv, env)  # warm the file cache (and numba's, if the command uses it)
            runs = [_run(argv, env) for _ in range(a.repeats)]
            results[name] = {
                "median_wall_s": round(statistics.median(w for w, _ in runs), 3),
                "median_cpu_s": round(statistics.median(c for _, c in runs), 3),
                "wall_s": [round(w, 3) for w, _ in runs],
            }
        out["commands"] = results
        out["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
