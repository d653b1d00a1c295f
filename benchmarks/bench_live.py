"""Live path load: valves x samples/s through OPC UA on loopback, CPU, latency, memory.

The simulated plant runs in its own process (``valvewatch sim-plant --speed 1``, real
time); the monitor (``MonitorService`` with its own OPC UA server) runs in this one,
instrumented. After the monitor has subscribed, the run is measured for ``--seconds``
of wall clock and one JSON object is printed:

* ``sustained_samples_per_s``: samples (valve x signal pairs) that reached the
  detector per wall-clock second, against the plant's ``target_samples_per_s``;
* ``monitor_cpu_share``: the monitor process's CPU time / wall time (1.0 = one core),
  split into ``detection`` (resampling, the streaming detector, the window evidence:
  ``process_many``, the valves due judged together), ``alarm_store`` (handing verdicts
  over to the store writer, with the alarm and status judged for display:
  ``ValveMonitor.prepare_commit``), ``store_writer`` (the writer thread's
  transactions, SQLite and Parquet: ``CommitJob.run``), ``publish`` (writing the
  monitor's OPC UA variables) and ``ingestion`` (the rest: asyncua's client receiving
  and decoding notifications, the sample callback, the event loop); each part is the
  CPU time of the thread it runs on;
* ``latency_s``: from the source time stamp of a window's last sample to the moment
  the monitor's server shows that window's status (median, p99, max), and, to tell
  transport from processing, ``arrival_to_published_s`` (from the arrival of that
  last sample in the monitor to the status shown) and ``arrival_lag_s`` (source time
  stamp to arrival, every 97th sample: the plant's own delays and the publishing
  interval);
* ``longest_flush_steps``: the longest call of each step of a flush (run the
  detectors, publish, hand commits over; and the longest single valve's transaction on
  the writer's thread) in wall-clock
  and CPU time: on an idle core the two
  are close, on a loaded machine the difference is time spent waiting for a core;
* ``first_burst_steps``: the flush steps after the first window end (``process``: the
  detectors, ``n`` windows judged; ``publish``: ``n`` valves shown), their start relative
  to the source time of the windows' last sample and their wall-clock time;
* ``gc_passes``: the cyclic garbage collector's passes during the run, by generation
  (count, total and longest time: a pass stops every thread of the monitor);
* ``rss_per_valve_kib``: growth of the monitor's resident memory from before the
  service starts (models loaded) to the end, per valve (it includes one-time costs:
  compare two valve counts for the cost of one more valve).

* ``load_average_1min``: the machine's load average at the end, and
  ``load_average_start`` before the plant starts; ``busy_jobs``: the busy loops
  (``--busy``) that ran beside the monitor, one core each.

Every valve's windows start together (one subscription, one start), so each window
end is a burst of ``valves`` windows at once: the latency reported is that burst's.
The defaults (1000 valves at 1 Hz for 400 s) see two such bursts: a window is 160
samples, 160 s at 1 Hz, so a run shorter than that measures no latency at all.

    nice python benchmarks/bench_live.py
    nice python benchmarks/bench_live.py --busy 1
    nice python benchmarks/bench_live.py --valves 100 --rate 10 --seconds 120
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from valvewatch.detection import calibrate_one_class_rule, detector_config
from valvewatch.excitation import band_limited_uniform
from valvewatch.live.config._config import load_config
from valvewatch.live.monitor._commit import CommitJob
from valvewatch.live.monitor._monitor import ValveMonitor
from valvewatch.live.opcua import _service
from valvewatch.live.opcua._server import MonitorServer
from valvewatch.live.opcua._service import MonitorService
from valvewatch.model import NarxPredictor, ValveModel
from valvewatch.valve import simulate

SRC = Path(__file__).resolve().parents[1] / "src"

CONFIG = """\
[source]
endpoint = "{endpoint}"
timeout_s = 30.0

[store]
path = "store"
flush_s = {flush}

[server]
endpoint = "opc.tcp://127.0.0.1:0"
"""

VALVE = """
[[valve]]
name = "{name}"
model = "model.json"
input = "ns=2;s=Plant/{name}/Input"
position = "ns=2;s=Plant/{name}/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
"""


def _model(folder: Path, dt: float, seed: int) -> None:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(3000, rng=g)
    y = simulate(u, dt=dt, noise_std=0.002, rng=g)
    m = NarxPredictor(na=1, nb=1, n_sigmoids=4, n_starts=1, analysis=False, rng=seed).fit(u, y)
    uc = band_limited_uniform(6000, rng=g)
    rule = calibrate_one_class_rule(m, uc, simulate(uc, dt=dt, noise_std=0.002, rng=g))
    det = detector_config(rule, window=160, dt=dt, calibration_step=rule.calibration_step_)
    ValveModel(m, detector=det).save(folder / "model.json")


def _rss_kib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1024


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _instrument(
    acc: dict[str, float], lags: list[float], arrivals: dict[str, dict[float, float]]
) -> None:
    """Time the monitor's parts (CPU time of this process) by wrapping them."""

    def timed(name, fn):
        def wrapper(*a, **k):
            t = time.thread_time()
            try:
                return fn(*a, **k)
            finally:
                acc[name] += time.thread_time() - t

        return wrapper

    # the service judges the valves due together (process_many, not ValveMonitor.process)
    _service.process_many = timed("detection", _service.process_many)
    ValveMonitor.prepare_commit = timed("alarm_store", ValveMonitor.prepare_commit)
    one_commit = timed("store_writer", CommitJob.run)

    def commit(*a, **k):  # on the writer's thread
        w, c = time.perf_counter(), time.thread_time()
        try:
            return one_commit(*a, **k)
        finally:
            _peak(acc, "valve_commit", time.perf_counter() - w, time.thread_time() - c)

    CommitJob.run = commit
    publish = MonitorServer.publish

    async def timed_publish(self, valve, st, **kw):
        t = time.thread_time()
        try:
            return await publish(self, valve, st, **kw)
        finally:
            acc["publish"] += time.thread_time() - t

    MonitorServer.publish = timed_publish
    on_sample = MonitorService._on_sample
    count = [0]

    def sample(self, node, val, dv):
        count[0] += 1
        now = time.time()
        if dv.SourceTimestamp is not None:
            ts = dv.SourceTimestamp.timestamp()
            if count[0] % 97 == 0:
                lags.append(now - ts)
            key = self._by_node.get(node.nodeid.to_string())
            if key is not None:  # the later of the two signals' arrivals
                # the last samples' arrivals of each valve: a dict of floats only, which
                # the garbage collector does not walk (the benchmark must not load it)
                seen = arrivals.setdefault(key[0], {})
                seen[round(ts, 3)] = now
                if len(seen) > 200:
                    del seen[next(iter(seen))]
        acc["samples"] += 1
        return on_sample(self, node, val, dv)

    MonitorService._on_sample = sample
    for name in ("process", "commit"):
        _track(MonitorService, name, acc)
    publish_all = MonitorService.publish

    async def tracked_publish(self, *a, **k):
        w, c, t = time.perf_counter(), time.thread_time(), time.time()
        n = 0
        try:
            n = await publish_all(self, *a, **k)
            return n
        finally:
            _peak(acc, "publish_all", time.perf_counter() - w, time.thread_time() - c)
            if n:
                TIMELINE.append(("publish", t, time.perf_counter() - w, n))

    MonitorService.publish = tracked_publish


def _watch_gc(acc: dict[str, float]) -> None:
    """Count the cyclic garbage collector's passes by generation, with their time."""
    started: list[float] = []

    def cb(phase, info):
        if phase == "start":
            started[:] = [time.perf_counter()]
        elif started:
            g = info["generation"]
            d = time.perf_counter() - started[0]
            acc[f"gc{g}_n"] += 1
            acc[f"gc{g}_s"] += d
            acc[f"gc{g}_max_s"] = max(acc[f"gc{g}_max_s"], d)

    gc.callbacks.append(cb)


def _peak(acc: dict[str, float], name: str, wall: float, cpu: float) -> None:
    """Keep the longest call of a flush step: its wall and CPU time."""
    if wall > acc[f"max_wall_{name}"]:
        acc[f"max_wall_{name}"], acc[f"max_cpu_{name}"] = wall, cpu


#: (step, wall-clock start, wall duration, windows or valves) of each flush step that
#: judged windows or showed valves: the timeline of a burst.
TIMELINE: list[tuple[str, float, float, int]] = []


def _track(cls, name: str, acc: dict[str, float]) -> None:
    fn = getattr(cls, name)

    def wrapper(*a, **k):
        w, c, t = time.perf_counter(), time.thread_time(), time.time()
        n = None
        try:
            n = fn(*a, **k)
            return n
        finally:
            _peak(acc, name, time.perf_counter() - w, time.thread_time() - c)
            if name == "process" and n:
                TIMELINE.append((name, t, time.perf_counter() - w, n))

    setattr(cls, name, wrapper)


def _stats(x: list[float]) -> dict[str, float | int | None]:
    if not x:
        return {"n": 0, "median": None, "p99": None, "max": None}
    a = np.asarray(x)
    return {
        "n": int(a.size),
        "median": round(float(np.median(a)), 4),
        "p99": round(float(np.quantile(a, 0.99)), 4),
        "max": round(float(a.max()), 4),
    }


async def _measure(cfg, seconds: float, dt: float, acc, lags, arrivals) -> dict:
    latencies: list[float] = []
    processing: list[float] = []
    last_end: dict[str, float] = {}

    latencies_end: list[float] = []  # source time of the windows' last samples

    def published(valve, st, wall):
        if st.last_window_end is not None and last_end.get(valve) != st.last_window_end:
            last_end[valve] = st.last_window_end
            latencies_end.append(st.last_window_end - dt)
            latencies.append(wall - (st.last_window_end - dt))
            arrived = arrivals.get(valve, {}).get(round(st.last_window_end - dt, 3))
            if arrived is not None:
                processing.append(wall - arrived)

    rss0 = _rss_kib()
    service = MonitorService(cfg, on_published=published)
    task = asyncio.ensure_future(service.run(handle_signals=False))
    t_wait = time.perf_counter()
    while not service.connected:
        if task.done():
            task.result()
        if time.perf_counter() - t_wait > 300:
            raise SystemExit("the monitor did not subscribe within 300 s")
        await asyncio.sleep(0.1)
    subscribe_s = time.perf_counter() - t_wait
    for k in list(acc):
        acc[k] = 0.0
    del lags[:]
    cpu0, wall0 = time.process_time(), time.perf_counter()
    await asyncio.sleep(seconds)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    parts = {k: acc[k] for k in ("detection", "alarm_store", "store_writer", "publish")}
    samples = acc["samples"]
    rss1 = _rss_kib()
    ends = sorted(latencies_end)
    burst = []
    if ends:  # the first burst: its windows' last source time, and the steps after it
        t_src = ends[0]
        burst = [
            {"step": a, "start_s": round(t - t_src, 3), "wall_s": round(d, 3), "n": n}
            for a, t, d, n in TIMELINE
            if t_src - 1.0 <= t <= t_src + 5.0
        ][:40]
    service.stop()
    await asyncio.wait_for(task, 120)
    windows = sum(m.seq for m in service.monitors.values())
    return {
        "subscribe_s": round(subscribe_s, 1),
        "wall_s": round(wall, 1),
        "windows": windows,
        "samples_received": int(samples),
        "cpu_s": round(cpu, 2),
        "parts_cpu_s": {k: round(v, 2) for k, v in parts.items()},
        "latencies": latencies,
        "processing": processing,
        "rss_growth_kib": rss1 - rss0,
        "longest_flush_steps": {
            k: {"wall_s": round(acc[f"max_wall_{k}"], 3), "cpu_s": round(acc[f"max_cpu_{k}"], 3)}
            for k in ("process", "publish_all", "commit", "valve_commit")
        },
        "first_burst": burst,
        "gc_passes": {
            f"generation_{g}": {
                "n": int(acc[f"gc{g}_n"]),
                "total_s": round(acc[f"gc{g}_s"], 3),
                "max_s": round(acc[f"gc{g}_max_s"], 3),
            }
            for g in range(3)
        },
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--valves", type=int, default=1000)
    p.add_argument("--rate", type=float, default=1.0, help="samples per second per valve")
    p.add_argument(
        "--seconds", type=float, default=400.0, help="measured wall-clock time (>= 2 windows)"
    )
    p.add_argument(
        "--busy", type=int, default=0, help="busy loops (one core each) beside the monitor"
    )
    p.add_argument("--flush", type=float, default=0.25, help="the monitor's flush_s")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    dt = 1.0 / a.rate
    acc: dict[str, float] = defaultdict(float)
    lags: list[float] = []
    arrivals: dict[str, dict[float, float]] = {}
    _instrument(acc, lags, arrivals)
    _watch_gc(acc)
    if a.seconds < 2 * 160 / a.rate:
        print(
            f"bench_live: --seconds {a.seconds:g} sees fewer than two windows of 160 samples "
            f"at {a.rate:g} Hz: no latency to measure beyond the first",
            file=sys.stderr,
        )
    load0 = os.getloadavg()[0]
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(a.busy)]
    try:
        r, plant_cpu = _run(a, dt, acc, lags, arrivals)
    finally:
        for b in busy:
            b.kill()
            b.wait(30)
    _report(a, r, plant_cpu, load0, lags)


def _run(a, dt, acc, lags, arrivals):
    """The plant in its own process, the monitor here, measured."""
    with tempfile.TemporaryDirectory(prefix="bench-live-") as tmp:
        folder = Path(tmp)
        _model(folder, dt, a.seed)
        env = {**os.environ, "PYTHONPATH": str(SRC)}
        code = "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"
        plant = subprocess.Popen(
            [sys.executable, "-c", code, "sim-plant", "--endpoint", "opc.tcp://127.0.0.1:0",
             "--valves", str(a.valves), "--dt", str(dt), "--speed", "1", "--noise-std",
             "0.002", "--seed", str(a.seed)],
            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, env=env, text=True,
        )  # fmt: skip
        try:
            assert plant.stderr is not None
            line = plant.stderr.readline()
            found = re.search(r"at (opc\.tcp://[\d.]+:\d+)", line)
            if not found:
                raise SystemExit(f"sim-plant did not start: {line}")
            text = CONFIG.format(endpoint=found.group(1), flush=a.flush)
            text += "".join(VALVE.format(name=f"V{i:03d}") for i in range(1, a.valves + 1))
            (folder / "monitor.toml").write_text(text)
            cfg = load_config(folder / "monitor.toml")
            plant_cpu0 = _cpu_s(plant.pid)
            r = asyncio.run(_measure(cfg, a.seconds, dt, acc, lags, arrivals))
            plant_cpu = _cpu_s(plant.pid) - plant_cpu0
        finally:
            plant.terminate()
            try:
                plant.wait(30)
            except subprocess.TimeoutExpired:
                plant.kill()
                plant.wait(30)
    return r, plant_cpu


def _report(a, r, plant_cpu: float, load0: float, lags: list[float]) -> None:
    wall, cpu = r["wall_s"], r["cpu_s"]
    parts = r["parts_cpu_s"]
    ingest = max(0.0, cpu - sum(parts.values()))
    out = {
        "valves": a.valves,
        "rate_hz": a.rate,
        "flush_s": a.flush,
        "target_samples_per_s": a.valves * a.rate,
        "sustained_samples_per_s": round(r["samples_received"] / 2 / wall, 1),
        "windows_judged": r["windows"],
        "measured_wall_s": wall,
        "subscribe_s": r["subscribe_s"],
        "monitor_cpu_share": round(cpu / wall, 3),
        "cpu_share_by_part": {
            **{k: round(v / wall, 3) for k, v in parts.items()},
            "ingestion": round(ingest / wall, 3),
        },
        "latency_s": _stats(r["latencies"]),
        "arrival_to_published_s": _stats(r["processing"]),
        "arrival_lag_s": _stats(lags),
        "longest_flush_steps": r["longest_flush_steps"],
        "gc_passes": r["gc_passes"],
        "first_burst_steps": r["first_burst"],
        "rss_growth_kib": round(r["rss_growth_kib"]),
        "rss_per_valve_kib": round(r["rss_growth_kib"] / a.valves, 1),
        "plant_cpu_share": round(plant_cpu / wall, 3),
        "load_average_start": round(load0, 1),
        "load_average_1min": round(os.getloadavg()[0], 1),
        "busy_jobs": a.busy,
        "cpus": os.cpu_count(),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
