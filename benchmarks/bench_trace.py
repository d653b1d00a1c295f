"""The position trace's size on disk and read time, for one valve-day; one JSON object.

Usage: python benchmarks/bench_trace.py [--dt 1.0] [--window 160] [--hours 24]
       [--per-commit 1] [--runs 5] [--seed 0]

Writes one valve's windows and traces through the store's own transaction, as the
monitor does (``--per-commit`` windows per transaction: at 1 s and 160-sample windows
the monitor commits each window as it ends, so one part per window), with samples of a
simulated valve (float32 in the file). Reported: the traces' bytes per valve-day as
written (one part per commit) and rewritten as one part for the day (what compaction
gives), the windows' bytes beside them, and the median time of ``Store.trace`` for an
hour and for the whole span, and of the dashboard's trace endpoint logic (read and
min/max-decimate to 1000 columns) over the whole span.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1.0)
    ap.add_argument("--window", type=int, default=160)
    ap.add_argument("--hours", type=float, default=24.0)
    ap.add_argument("--per-commit", type=int, default=1)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    import pyarrow.parquet as pq

    from valvewatch.excitation import band_limited_uniform
    from valvewatch.live import NE107, Store, TraceRecord, WindowRecord
    from valvewatch.live.store._traces import TRACES, write_trace_parts
    from valvewatch.valve import simulate
    from valvewatch.web._data import StoreReader

    g = np.random.default_rng(a.seed)
    n_win = int(a.hours * 3600 / a.dt) // a.window
    n = n_win * a.window
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    yhat = simulate(u)  # a prediction: the noise-free valve
    t0 = 1_797_292_800.0  # 2026-12-15T00:00Z
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "store"
        traces = []
        with Store(path, create=True) as s:
            for k0 in range(0, n_win, a.per_commit):
                with s.transaction("V001") as tx:
                    recs, trs = [], []
                    for k in range(k0, min(n_win, k0 + a.per_commit)):
                        sl = slice(k * a.window, (k + 1) * a.window)
                        start = t0 + k * a.window * a.dt
                        end = start + a.window * a.dt
                        seq = tx.next_seq + len(recs)
                        recs.append(
                            WindowRecord(seq, start, end, 1.0, 1.0, 0.01, 0.1, 0.35, 0.3,
                                         False, NE107.NORMAL)
                        )  # fmt: skip
                        trs.append(
                            TraceRecord(
                                seq, start, end, a.dt,
                                (20 + 80 * u[sl]).astype(np.float32),
                                (100 * y[sl]).astype(np.float32),
                                (100 * yhat[sl]).astype(np.float32),
                            )
                        )  # fmt: skip
                    tx.add_windows(recs)
                    tx.add_traces(trs)
                    traces += trs

        def size(sub: str) -> int:
            return sum(p.stat().st_size for p in (path / sub).rglob("*.parquet"))

        written = size(TRACES)
        windows = size("windows")
        n_parts = len(list((path / TRACES).rglob("*.parquet")))
        one = Path(tmp) / "one"
        write_trace_parts(one, "V001", traces)
        compacted = sum(p.stat().st_size for p in one.rglob("*.parquet"))
        rows = sum(pq.read_metadata(p).num_rows for p in (path / TRACES).rglob("*.parquet"))

        def median_time(fn: object) -> float:
            times = []
            for _ in range(a.runs):
                t = time.perf_counter()
                fn()  # type: ignore[operator]
                times.append(time.perf_counter() - t)
            return statistics.median(times)

        with Store(path) as s:
            hour = median_time(lambda: s.trace("V001", t0 + 3600.0, t0 + 7200.0))
            whole = median_time(lambda: s.trace("V001"))
        reader = StoreReader(path)
        span = n * a.dt
        chart = median_time(lambda: reader.trace("V001", t0, t0 + span, 1000))
    days = a.hours / 24.0
    print(
        json.dumps(
            {
                "dt_s": a.dt,
                "window": a.window,
                "hours": a.hours,
                "samples": n,
                "windows": n_win,
                "windows_per_commit": a.per_commit,
                "trace_parts": n_parts,
                "trace_rows": rows,
                "trace_bytes_per_valve_day_as_written": round(written / days),
                "trace_bytes_per_valve_day_one_part": round(compacted / days),
                "window_bytes_per_valve_day_as_written": round(windows / days),
                "bytes_per_sample_one_part": round(compacted / n, 2),
                "read_hour_s": round(hour, 4),
                "read_all_s": round(whole, 4),
                "endpoint_all_1000_columns_s": round(chart, 4),
                "runs": a.runs,
                "seed": a.seed,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
