"""The dashboard's load times on a large store; one JSON object.

Usage: python benchmarks/bench_dashboard.py [--valves 1000] [--year-windows 197100]
       [--runs 5] [--store DIR] [--screenshots DIR]

The store (written through the store's own API by ``build_sample_store``) has
``--valves`` valves with 20 windows each, and V001 with a year of 160-sample windows
at 1 s (197 100 windows, one Parquet part per day). A real ``valvewatch serve``
(uvicorn) runs on 127.0.0.1. Reported, median of ``--runs``:

* server time (request to the whole response, over loopback HTTP) of ``/api/valves``
  (cold: the first request after start, which reads every valve's last window; warm:
  the caches hold), of ``/api/valves/V001/windows`` over the last day and over the
  whole year decimated to 1000 columns (cold: the year read from Parquet);
* in headless Chromium, time from navigation to the fleet's tiles drawn and to the
  valve page's first chart, and from a click on "1y" to the year's chart drawn.
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from valvewatch.web import build_sample_store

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
    ap.add_argument("--screenshots", type=Path, help="write the pages' screenshots here")
    a = ap.parse_args()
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
    proc, url = _start(store)
    try:
        result = {
            "valves": a.valves,
            "year_windows": a.year_windows,
            "store_build_s": build_s,
            "server": _server_times(url, a.runs),
            "browser": _browser_times(url, a.runs, a.screenshots)
            if Path(CHROMIUM).exists()
            else None,
        }
    finally:
        proc.terminate()
        proc.wait(20)
        tmp.cleanup()
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
