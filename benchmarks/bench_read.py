"""Reading speed and memory of the data readers on a 1-million-row record of two signals.

Usage: python benchmarks/bench_read.py [--rows 1000000] [--repeats 5] [--variants plain,...]

Writes the files into a temporary folder, then for each variant reads it ``repeats``
times with :func:`valvewatch.data.read_dataset`, each run in a fresh interpreter so
that the peak resident memory (``ru_maxrss``) belongs to that one read. Prints one
JSON object: per variant the median and the spread of the wall time, the peak RSS
above the interpreter's baseline (imports done), the tracemalloc peak, and the
ratio of those to the size of the data (rows x 3 float64 columns).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

VARIANTS = ("plain", "semicolon-decimal-comma", "iso-time", "irregular-resampled", "parquet")

CHILD = r"""
import json, resource, sys, time, tracemalloc
import valvewatch.data as d


def high_water_kib():
    # VmHWM is reset by exec; ru_maxrss is not (on Linux it keeps the parent's peak)
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


path, kwargs, trace = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3] == "1"
base = high_water_kib()
if trace:
    tracemalloc.start()
t0 = time.perf_counter()
ds = d.read_dataset(path, **kwargs)
wall = time.perf_counter() - t0
peak_tm = tracemalloc.get_traced_memory()[1] if trace else None
peak = high_water_kib()
print(json.dumps({"wall_s": wall, "rss_base_kib": base, "rss_peak_kib": peak,
                  "tracemalloc_peak_b": peak_tm, "samples": ds.n_samples,
                  "segments": len(ds.segments)}))
"""


def _write(folder: Path, rows: int, variant: str) -> tuple[Path, dict]:
    rng = np.random.default_rng(0)
    t = np.arange(rows) * 0.1
    p = 20 + 80 * rng.random(rows)
    x = rng.random(rows)
    if variant == "plain":
        f = folder / "plain.csv"
        pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_csv(
            f, index=False, float_format="%.6f"
        )
        return f, {}
    if variant == "semicolon-decimal-comma":
        f = folder / "semi.csv"
        pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_csv(
            f, index=False, sep=";", decimal=",", float_format="%.6f"
        )
        return f, {}
    if variant == "iso-time":
        f = folder / "iso.csv"
        stamps = pd.Timestamp("2024-01-01T00:00:00Z") + pd.to_timedelta(t, "s")
        pd.DataFrame(
            {
                "time": stamps.strftime("%Y-%m-%dT%H:%M:%S.%f+00:00"),
                "pressure_kpa": p,
                "position": x,
            }
        ).to_csv(f, index=False, float_format="%.6f")
        return f, {}
    if variant == "irregular-resampled":
        f = folder / "irregular.csv"
        ti = t + rng.uniform(-0.03, 0.03, rows)
        ti[0] = 0.0
        keep = rng.random(rows) > 0.01  # 1 % of rows lost
        pd.DataFrame({"time_s": ti[keep], "pressure_kpa": p[keep], "position": x[keep]}).to_csv(
            f, index=False, float_format="%.6f"
        )
        return f, {"dt": 0.1}
    f = folder / "data.parquet"
    pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_parquet(f)
    return f, {}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    args = ap.parse_args()
    data_bytes = args.rows * 3 * 8
    out: dict = {
        "rows": args.rows,
        "data_bytes": data_bytes,
        "repeats": args.repeats,
        "variants": {},
    }
    with tempfile.TemporaryDirectory() as tmp:
        for variant in args.variants.split(","):
            path, kwargs = _write(Path(tmp), args.rows, variant)
            runs = []
            for i in range(args.repeats + 1):
                trace = i == args.repeats  # one extra run under tracemalloc (slower, not timed)
                argv = [sys.executable, "-X", "faulthandler", "-c", CHILD, str(path)]
                argv += [json.dumps(kwargs), "1" if trace else "0"]
                res = subprocess.run(argv, capture_output=True, text=True, check=False)
                if res.returncode != 0:
                    sys.exit(
                        f"{variant}: the reading failed ({res.returncode}): {res.stderr[-2000:]}"
                    )
                runs.append(json.loads(res.stdout))
            timed = runs[:-1]
            walls = [r["wall_s"] for r in timed]
            rss = statistics.median((r["rss_peak_kib"] - r["rss_base_kib"]) * 1024 for r in timed)
            tm = runs[-1]["tracemalloc_peak_b"]
            out["variants"][variant] = {
                "file_bytes": path.stat().st_size,
                "wall_s_median": statistics.median(walls),
                "wall_s_min": min(walls),
                "wall_s_max": max(walls),
                "rss_growth_bytes_median": rss,
                "rss_growth_over_data": rss / data_bytes,
                "tracemalloc_peak_bytes": tm,
                "tracemalloc_peak_over_data": tm / data_bytes,
                "samples": timed[0]["samples"],
                "segments": timed[0]["segments"],
                "kwargs": kwargs,
            }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
