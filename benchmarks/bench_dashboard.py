"""The dashboard's load times on a large store; one JSON object.

Usage: python benchmarks/bench_dashboard.py [--valves 1000] [--year-windows 197100]
       [--runs 5] [--store DIR] [--results DIR] [--screenshots DIR] [--no-browser]

The store (written through the store's own API by ``build_sample_store`` of
``tests/web/sample_store.py``) has
``--valves`` valves with 20 windows each, and V001 with a year of 160-sample windows
at 1 s (197 100 windows, one Parquet part per day). A real ``valvewatch serve``
(uvicorn) runs on 127.0.0.1. Reported, median of ``--runs``:

* server time (request to the whole response, over loopback HTTP) of ``/api/valves``
  (cold: the first request after start, which reads every valve's last window; warm:
  the caches hold), of ``/api/valves/V001/windows`` over the last day and over the
  whole year decimated to 1000 columns (cold: the year read from Parquet);
* ``/api/valves`` right after an alarm action changed the store (the fleet view is
  read again: every valve's state, the last windows from their cache), and the delay
  from that commit to the ``change`` event on an open ``/api/events`` stream;
* in headless Chromium, time from navigation to the fleet's tiles drawn and to the
  valve page's first chart, and from a click on "1y" to the year's chart drawn;
* the same fleet request, a valve's windows and the tiles in the browser over a fleet
  results directory of ``--valves`` valves (135 windows each, 6 h of 160 s windows),
  written in the layout and schema of ``valvewatch fleet detect`` (its
  ``SUMMARY_COLUMNS`` and ``WINDOW_COLUMNS``) with made-up numbers: a real detect run
  over 1000 valves is hours on a small machine, and the dashboard reads only the files.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "web"))
from sample_store import build_sample_store

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking"]
ARGS += ["--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
YEAR_END = 1_797_336_000.0


def _get(url: str) -> tuple[float, int]:
    t = time.perf_counter()
    body = urllib.request.urlopen(url, timeout=120).read()
    return time.perf_counter() - t, len(body)


def _start(store: Path) -> tuple[subprocess.Popen[bytes], str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "valvewatch", "serve", str(store), "--port", str(port)]
    proc = subprocess.Popen([*cmd, "--poll", "60"])
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            urllib.request.urlopen(url + "/static/common.js", timeout=2).read()
            return proc, url
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                raise SystemExit("the server did not start") from None
            time.sleep(0.2)


def _server_times(url: str, runs: int) -> dict[str, object]:
    out: dict[str, object] = {}
    year = f"{url}/api/valves/V001/windows?since=2025-12-15T12:00Z&points=1000"
    day = f"{url}/api/valves/V001/windows?points=1000"
    for name, u in (("api_valves", f"{url}/api/valves"), ("windows_year", year)):
        cold, size = _get(u)
        warm = [_get(u)[0] for _ in range(runs)]
        out[name] = {"cold_s": cold, "warm_median_s": statistics.median(warm), "bytes": size}
    warm = [_get(day)[0] for _ in range(runs)]
    out["windows_day"] = {"warm_median_s": statistics.median(warm), "bytes": _get(day)[1]}
    return out


def _change_times(url: str, store: Path, runs: int) -> dict[str, object]:
    """/api/valves after a commit, and the commit's delay to the change event."""
    import threading

    import httpx

    from valvewatch.live import Store, apply_action

    fleet, pushed = [], []
    with httpx.stream("GET", url + "/api/events", timeout=60) as r:
        lines = r.iter_lines()
        next(lines)
        got = threading.Event()

        def read() -> None:
            with contextlib.suppress(httpx.HTTPError):  # the stream closes at the end
                for line in lines:
                    if line.startswith("event: change"):
                        got.set()

        threading.Thread(target=read, daemon=True).start()
        for i in range(runs):
            got.clear()
            with Store(store) as s:
                t0 = time.perf_counter()
                if i % 2 == 0:
                    apply_action(s, "V003", "shelve", time.time(), duration_s=3600.0)
                else:
                    apply_action(s, "V003", "unshelve", time.time())
            if not got.wait(30):
                raise SystemExit("no change event within 30 s")
            pushed.append(time.perf_counter() - t0)
            fleet.append(_get(url + "/api/valves")[0])
    return {
        "api_valves_after_change_median_s": statistics.median(fleet),
        "change_event_delay_median_s": statistics.median(pushed),
    }


def build_results(path: Path, valves: int, rng: int = 0) -> float:
    """A fleet results directory of ``valves`` valves in ``fleet detect``'s layout; seconds."""
    from valvewatch.fleet import SUMMARY_COLUMNS, WINDOW_COLUMNS, windows_path

    t = time.perf_counter()
    g = np.random.default_rng(rng)
    n, start = 135, YEAR_END - 135 * 160.0
    rows = []
    for i in range(1, valves + 1):
        name = f"V{i:04d}"
        faulty_valve = i % 20 == 3
        thr = float(g.uniform(0.05, 0.6))
        score = g.gamma(2.0, thr / 8, n) + (np.linspace(0, 3 * thr, n) if faulty_valve else 0)
        faulty = score > thr
        t0 = start + 160.0 * np.arange(n)
        w = pd.DataFrame({
            "window": np.arange(n), "start": 160 * np.arange(n), "end": 160 * np.arange(1, n + 1),
            "start_time_s": t0, "end_time_s": t0 + 160.0,
            "start_time": pd.to_datetime(t0, unit="s", utc=True),
            "end_time": pd.to_datetime(t0 + 160.0, unit="s", utc=True),
            "energy_input": g.uniform(40, 80, n), "energy_output": g.uniform(30, 60, n),
            "energy_residual": score, "score": score, "threshold": thr, "ratio": score / thr,
            "residual_rms_pct": 100 * np.sqrt(score / 160), "faulty": faulty,
        })[list(WINDOW_COLUMNS)]  # fmt: skip
        p = windows_path(path, name)
        p.parent.mkdir(parents=True, exist_ok=True)
        w.to_parquet(p, index=False)
        k = int(faulty.sum())
        first = float(t0[faulty][0]) if k else np.nan
        rows.append({
            "valve": name, "state": "done", "reason": None, "samples": 160 * n, "windows": n,
            "faulty": k, "faulty_fraction": k / n, "first_fault_time_s": first,
            "first_fault_time": pd.to_datetime(first, unit="s", utc=True),
            "alarm_time_s": first if faulty_valve else np.nan,
            "alarm_time": pd.to_datetime(first if faulty_valve else np.nan, unit="s", utc=True),
            "score_trend_per_day": 0.0, "ratio_trend_per_day": 0.0,
            "max_ratio": float((score / thr).max()), "threshold": thr,
            "false_alarm_rate": 0.01, "alarm_count": 10, "block": 20,
            "status": "Maintenance required" if faulty_valve else "Good",
            "status_code": 4 if faulty_valve else 0,
            "diagnosis_fault": "friction" if faulty_valve else None,
            "diagnosis_size": 6.0 if faulty_valve else np.nan,
            "diagnosis_unit": "% of stroke" if faulty_valve else None,
        })  # fmt: skip
    pd.DataFrame(rows)[list(SUMMARY_COLUMNS)].to_parquet(path / "summary.parquet", index=False)
    return time.perf_counter() - t


def _results_times(path: Path, runs: int, browser: bool) -> dict[str, object]:
    proc, url = _start(path)
    try:
        cold, size = _get(url + "/api/valves")
        warm = [_get(url + "/api/valves")[0] for _ in range(runs)]
        one = [_get(url + "/api/valves/V0003/windows?points=1000")[0] for _ in range(runs)]
        out: dict[str, object] = {
            "api_valves": {
                "cold_s": cold, "warm_median_s": statistics.median(warm), "bytes": size,
            },
            "windows_warm_median_s": statistics.median(one),
        }  # fmt: skip
        if browser:
            out["browser_fleet_tiles_ms_median"] = _browser_fleet(url, runs)
    finally:
        proc.terminate()
        proc.wait(20)
    return out


def _browser_fleet(url: str, runs: int) -> float:
    from playwright.sync_api import sync_playwright

    fleet = []
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        for _ in range(runs):
            ctx = b.new_context(viewport={"width": 1280, "height": 900})
            pg = ctx.new_page()
            pg.set_default_timeout(120000)
            pg.goto(url + "/")
            pg.wait_for_selector("body[data-ready='1']")
            fleet.append(
                pg.evaluate("() => performance.getEntriesByName('vw-first-render')[0].startTime")
            )
            ctx.close()
        b.close()
    return statistics.median(fleet)


def _browser_times(url: str, runs: int, shots: Path | None) -> dict[str, object]:
    from playwright.sync_api import sync_playwright

    fleet, valve, year = [], [], []
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        for _ in range(runs):
            ctx = b.new_context(viewport={"width": 1280, "height": 900})
            pg = ctx.new_page()
            pg.set_default_timeout(120000)
            pg.goto(url + "/")
            pg.wait_for_selector("body[data-ready='1']")
            fleet.append(
                pg.evaluate("() => performance.getEntriesByName('vw-first-render')[0].startTime")
            )
            pg.goto(url + "/valves/V001")
            pg.wait_for_selector("body[data-ready='1']")
            valve.append(
                pg.evaluate("() => performance.getEntriesByName('vw-first-chart')[0].startTime")
            )
            t0 = pg.evaluate("() => performance.now()")
            pg.click("button[data-span='1y']")
            pg.wait_for_function(
                "() => document.querySelector('#span-label').textContent.includes('columns')"
            )
            year.append(pg.evaluate("() => performance.now()") - t0)
            if shots is not None:  # the year's chart, then the fleet
                shots.mkdir(parents=True, exist_ok=True)
                pg.screenshot(path=str(shots / "dashboard-valve-year.png"))
                pg.goto(url + "/")
                pg.wait_for_selector("body[data-ready='1']")
                pg.screenshot(path=str(shots / "dashboard-fleet-1000.png"))
                shots = None
            ctx.close()
        b.close()
    return {
        "fleet_tiles_ms_median": statistics.median(fleet),
        "valve_first_chart_ms_median": statistics.median(valve),
        "valve_year_redraw_ms_median": statistics.median(year),
        "runs": runs,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--valves", type=int, default=1000)
    ap.add_argument("--year-windows", type=int, default=197_100)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--store", type=Path, help="reuse (or build) the store here")
    ap.add_argument("--results", type=Path, help="reuse (or build) the fleet results here")
    ap.add_argument("--screenshots", type=Path, help="write the pages' screenshots here")
    ap.add_argument("--no-browser", action="store_true", help="server times only")
    a = ap.parse_args()
    browser = Path(CHROMIUM).exists() and not a.no_browser
    tmp = tempfile.TemporaryDirectory()
    store = a.store or Path(tmp.name) / "store"
    build_s = None
    if not (store / "journal.sqlite").exists():
        t = time.perf_counter()
        build_sample_store(
            store, valves=a.valves, windows=20, end=YEAR_END, long_valve="V001",
            long_windows=a.year_windows, rng=0,
        )  # fmt: skip
        build_s = time.perf_counter() - t
    results = a.results or Path(tmp.name) / "results"
    results_build_s = None
    if not (results / "summary.parquet").exists():
        results_build_s = build_results(results, a.valves)
    proc, url = _start(store)
    try:
        result = {
            "valves": a.valves,
            "year_windows": a.year_windows,
            "store_build_s": build_s,
            "server": _server_times(url, a.runs),
            "after_change": _change_times(url, store, a.runs),
            "browser": _browser_times(url, a.runs, a.screenshots) if browser else None,
        }
    finally:
        proc.terminate()
        proc.wait(20)
    try:
        result["results_build_s"] = results_build_s
        result["results"] = _results_times(results, a.runs, browser)
        result["load_average"] = list(os.getloadavg())
    finally:
        tmp.cleanup()
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
