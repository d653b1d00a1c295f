"""One burst of the live monitor: many valves' windows ending at the same sample; JSON.

Usage: python benchmarks/bench_burst.py [--valves 1000] [--bursts 5] [--seed 0]

``bench_live``'s model (1 lag, 4 sigmoids, one-class rule, 160-sample windows at 1 Hz),
loaded once per valve as the monitor's configuration loads it; every valve gets the same
samples in the same chunks (30 s of samples, then the detectors run, as the service runs
them every 30 s; the last 10 samples of a window complete it). The burst, every valve's
window completing at once, is timed in CPU time (which a loaded machine inflates least)
two ways on two sets of monitors: one by one (``ValveMonitor.process``, the loop the
service had) and together (``process_many``: the predictors' free runs in one call per
network shape), and the status preview that the service shows next
(``ValveMonitor.preview``). The first window is not timed (numba's kernels load in it).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_live

from valvewatch.excitation import band_limited_uniform
from valvewatch.live.config._config import load_config
from valvewatch.live.monitor import ValveMonitor, process_many
from valvewatch.valve import simulate

T0 = 1.7e9


def _bursts(cfg, u, y, bursts: int, together: bool) -> tuple[list[float], list[float]]:
    """CPU seconds of each burst's detectors and of its status previews."""
    mons = [ValveMonitor(v, None, now=T0 + 1e6) for v in cfg.valves]

    def feed(a: int, b: int) -> None:
        for m in mons:
            for k in range(a, b):
                m.add("input", T0 + k, 20 + 80 * u[k], now=T0 + k)
                m.add("position", T0 + k, 100 * y[k], now=T0 + k)

    def judge() -> int:
        return sum(process_many(mons)) if together else sum(m.process() for m in mons)

    detect, preview = [], []
    for w in range(bursts + 1):
        base = 160 * w
        for a in range(base, base + 150, 30):
            feed(a, a + 30)
            judge()
        feed(base + 150, base + 160)
        c0 = time.process_time()
        n = judge()
        c1 = time.process_time()
        for m in mons:
            m.preview(None)
        c2 = time.process_time()
        assert n == len(mons), f"{n} windows judged of {len(mons)}"
        if w:
            detect.append(c1 - c0)
            preview.append(c2 - c1)
        for m in mons:
            m.prepare_commit(now=0.0)
    return detect, preview


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--valves", type=int, default=1000)
    ap.add_argument("--bursts", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-burst-") as tmp:
        folder = Path(tmp)
        bench_live._model(folder, 1.0, a.seed)
        text = bench_live.CONFIG.format(endpoint="opc.tcp://127.0.0.1:4840", flush=0.25)
        text += "".join(bench_live.VALVE.format(name=f"V{i:04d}") for i in range(a.valves))
        (folder / "monitor.toml").write_text(text)
        cfg = load_config(folder / "monitor.toml")
    g = np.random.default_rng(a.seed + 1)
    n = 160 * (a.bursts + 1)
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, dt=1.0, noise_std=0.002, rng=g)
    out: dict[str, object] = {"valves": a.valves, "bursts": a.bursts}
    for name, together in (("one_by_one", False), ("together", True)):
        detect, preview = _bursts(cfg, u, y, a.bursts, together)
        out[name] = {
            "detectors_cpu_s": [round(x, 4) for x in detect],
            "detectors_cpu_s_median": round(float(np.median(detect)), 4),
            "preview_cpu_s_median": round(float(np.median(preview)), 4),
        }
    out["load_average_1min"] = round(os.getloadavg()[0], 1)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
