"""Diagnosis of the paper's valve and four others: timing and the trial tables; one JSON object.

Usage: python benchmarks/bench_diagnosis.py [--trials 20] [--seed 0] [--segment 800]
                                            [--repeats 7]

Timing (``timing``): the median over ``--repeats`` runs of

* ``identify_s``: :func:`valvewatch.diagnosis.identify_valve` on a 3000-sample healthy
  record of the paper's valve (noise 0.002);
* ``diagnose_window_s``: :func:`valvewatch.diagnosis.diagnose` of one flagged
  160-sample window (friction 5 -> 10 %);
* ``diagnose_run_s``: the same for a run of five flagged windows (800 samples);
* ``diagnose_run_onset_s``: the run of five windows with the onset fitted
  (``onset=True``);
* ``diagnose_window_ramp_s``, ``diagnose_run_onset_ramp_s``: one window and the run of
  five with the onset fitted, friction ramping 5 -> 10 % over the record;
* ``..._constant_only_s``: the window and the run with ``ramps=False`` (no ramp
  hypotheses, as before they were added), for comparison.

Each is also given as CPU time (``cpu``), which a loaded machine inflates less.

Trials (``trials``): :func:`valvewatch.diagnosis.diagnosis_trials` with ``--trials``
trials per valve of every case of :func:`valvewatch.diagnosis.issue_cases`, each on a
fresh ``--segment``-sample record, the healthy valve identified on a fresh 3000-sample
record per trial. ``trials_onset``: the same, but each fault begins at a random sample
of the segment's first 160 and the onset is fitted (``onset=True``).
``trials_one_window``: the fault throughout, single 160-sample windows.
``trials_ramp``: ramping faults (``ramp=True``), onsets fitted. ``--timing-only`` skips
the trials.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from dataclasses import replace

import numpy as np

from valvewatch.diagnosis import diagnose, diagnosis_trials, identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

_CPU: dict[str, float] = {}


def _median_time(fn, repeats: int, name: str = "") -> float:
    times, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    if name:
        _CPU[name] = statistics.median(cpu)
    return statistics.median(times)


def timing(repeats: int, seed: int) -> dict[str, float]:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(3000, rng=g)
    y = simulate(u, dt=0.1, noise_std=0.002, rng=g)
    healthy = identify_valve(u, y, 0.1, rng=g)  # also compiles and warms the simulator
    uf = band_limited_uniform(900, rng=g)
    yf = simulate(uf, replace(ValveParams(), friction=0.10), dt=0.1, noise_std=0.002, rng=g)
    uf, yf = uf[100:], yf[100:]
    diagnose(uf[:160], yf[:160], 0.1, healthy)
    ur = band_limited_uniform(900, rng=g)
    ramp = [FaultSpec("friction", 0.10, 0, 900)]
    yr = simulate(ur, dt=0.1, faults=ramp, noise_std=0.002, rng=g)
    ur, yr = ur[100:], yr[100:]
    runs = {
        "identify_s": lambda: identify_valve(u, y, 0.1, rng=0),
        "diagnose_window_s": lambda: diagnose(uf[:160], yf[:160], 0.1, healthy),
        "diagnose_run_s": lambda: diagnose(uf, yf, 0.1, healthy),
        "diagnose_run_onset_s": lambda: diagnose(uf, yf, 0.1, healthy, onset=True),
        "diagnose_window_ramp_s": lambda: diagnose(ur[-160:], yr[-160:], 0.1, healthy),
        "diagnose_run_onset_ramp_s": lambda: diagnose(ur, yr, 0.1, healthy, onset=True),
        "diagnose_window_constant_only_s": lambda: diagnose(
            uf[:160], yf[:160], 0.1, healthy, ramps=False
        ),
        "diagnose_run_onset_constant_only_s": lambda: diagnose(
            uf, yf, 0.1, healthy, onset=True, ramps=False
        ),
    }
    out = {name: _median_time(fn, repeats, name) for name, fn in runs.items()}
    out["cpu"] = dict(_CPU)
    out["load_average"] = os.getloadavg()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--segment", type=int, default=800)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--timing-only", action="store_true", help="skip the trials")
    args = ap.parse_args()
    t0 = time.perf_counter()
    out = {
        "command": "python benchmarks/bench_diagnosis.py "
        f"--trials {args.trials} --seed {args.seed} --segment {args.segment} "
        f"--repeats {args.repeats}" + (" --timing-only" if args.timing_only else ""),
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
        "timing": timing(args.repeats, args.seed),
    }
    if not args.timing_only:
        out.update(trial_sets(args))
    out["wall_s"] = time.perf_counter() - t0
    print(json.dumps(out, indent=1))


def trial_sets(args: argparse.Namespace) -> dict[str, object]:
    return {
        "trials": diagnosis_trials(
            trials=args.trials, segment=args.segment, rng=args.seed
        ).to_dict(),
        "trials_onset": diagnosis_trials(
            trials=args.trials, segment=args.segment, onset=True, rng=args.seed + 2
        ).to_dict(),
        "trials_one_window": diagnosis_trials(
            trials=args.trials, segment=160, rng=args.seed + 1
        ).to_dict(),
        "trials_ramp": diagnosis_trials(
            trials=args.trials, segment=args.segment, onset=True, ramp=True, rng=args.seed
        ).to_dict(),
    }


if __name__ == "__main__":
    main()
