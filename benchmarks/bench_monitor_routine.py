"""The monitor's CPU per window with and without the routine-data judgement; JSON.

Usage: python benchmarks/bench_monitor_routine.py [--valves 20] [--repeats 3] [--seed 0]

A model trained (fast settings) on a healthy closed-loop hour of the paper's valve (PI
loop, first-order process, 1 s samples, setpoint steps every 120-300 s), with its
``routine`` section; two hours of the same loop with friction 5 -> 7 % from 5400 s. They
are fed to ``--valves`` monitors in blocks of 60 samples and stepped together
(:func:`process_many`, as the service does), once with the model as trained and once
with its ``routine`` section removed (the rule's two verdicts only), with the compiled
valve kernel loaded (as in a monitor that has run a minute). Reported: the process CPU
time per window over the second hour (the first fills each valve's caches: the noise
model's moments per window length), the median of ``--repeats`` runs, which a loaded
machine inflates least; whether the routine verdicts equal ``detect``'s; and the CPU per
window of ``detect``'s routine judgement of the whole record (``PhysicalDetector.judge``,
the median of ``--repeats`` runs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np


def _loop(seed, faults=(), seconds=3600.0):
    from valvewatch.closedloop import (
        Historian,
        LoadDisturbance,
        SetpointSchedule,
        paper_valve,
        simulate_loop,
    )
    from valvewatch.valve import ValveParams

    return simulate_loop(
        seconds, dt=1.0, valve=paper_valve(ValveParams(), list(faults)),
        setpoint=SetpointSchedule(), load=LoadDisturbance(walk_std=0.1),
        historian=Historian(position_noise_std=0.002), rng=seed,
    )  # fmt: skip


def _cfg(model, name):
    from valvewatch.live import AlarmConfig, TrainingEnvelope
    from valvewatch.live.config._config import ValveConfig

    rule, window, _ = model.rule()
    return ValveConfig(
        name=name, model_path="v.json", input=f"Plant/{name}/Input",
        position=f"Plant/{name}/Position", input_range=(20.0, 100.0), position_range=(0.0, 1.0),
        dt=1.0, window=window, max_gap_s=3.0, resample="linear", stale_after_s=20.0,
        envelope=TrainingEnvelope(), alarm=AlarmConfig(), predictor=model.network, rule=rule,
        model=model,
    )  # fmt: skip


def _run(model, n_valves, t, p, y):
    """CPU seconds and windows of ``n_valves`` monitors fed the record, and the first
    monitor's verdict words."""
    from valvewatch.live.monitor import ValveMonitor, process_many

    mons = [ValveMonitor(_cfg(model, f"V{i:03d}")) for i in range(1, n_valves + 1)]
    half = t.size // 2  # timed: the second half (the first fills each valve's caches)
    c0 = 0.0
    for a in range(0, t.size, 60):
        if a == half:
            c0, n0 = time.process_time(), sum(len(m.pending) for m in mons)
        for m in mons:
            for k in range(a, min(a + 60, t.size)):
                m.add("input", float(t[k]), float(p[k]))
                m.add("position", float(t[k]), float(y[k]))
        process_many(mons)
    cpu = time.process_time() - c0
    n = sum(len(m.pending) for m in mons) - n0
    return cpu, n, [pw.verdict_word for pw in mons[0].pending]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--valves", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    from valvewatch.data import Dataset
    from valvewatch.pipeline import (
        TrainingSettings,
        detect_record,
        routine_detector,
        train_valve_model,
    )
    from valvewatch.valve import FaultSpec, simulate
    from valvewatch.valve._simulator import PYTHON_RUN_LIMIT

    fast = TrainingSettings(
        na=1, nb=1, nk=1, n_du=0, sigmoids=2, starts=1, average=1, references=2, seed=a.seed
    )
    t0 = 1_797_292_800.0

    def dataset(rec):
        kpa = np.asarray(rec.pressure_kpa, dtype=np.float64)
        u = (kpa - 20.0) / (100.0 - 20.0)
        return Dataset(u=u, y=np.asarray(rec.position), dt=1.0,
                       time_s=t0 + np.asarray(rec.time_s)), kpa  # fmt: skip

    train, val = dataset(_loop(a.seed + 1))[0].hold_out(0.25, fast.min_piece)
    model = train_valve_model(train, val, fast).model
    ds, kpa = dataset(_loop(a.seed + 8, [FaultSpec("friction", 0.07, 5400)], 7200.0))
    t, y = np.asarray(ds.time_s), np.asarray(ds.y)
    want = [w["verdict"] for w in detect_record(model, ds, routine=True).windows()]
    out = {"valves": a.valves, "samples_per_valve": int(t.size), "dt_s": 1.0}
    # a monitor that runs for more than a minute has loaded the compiled valve kernel
    # (short simulations run in Python until PYTHON_RUN_LIMIT samples): load it now
    simulate(np.full((1, PYTHON_RUN_LIMIT + 1), 0.5), dt=1.0)
    for label, m in (("rule_only", model.replace(routine=None)), ("routine", model)):
        _run(m, 1, t, kpa, y)  # warm up: imports
        runs = [_run(m, a.valves, t, kpa, y) for _ in range(a.repeats)]
        cpu = statistics.median(r[0] for r in runs)
        n = runs[0][1]
        out[label] = {"windows": n, "cpu_s": round(cpu, 3),
                      "cpu_ms_per_window": round(1e3 * cpu / n, 3)}  # fmt: skip
        if label == "routine":
            out["routine_equals_detect"] = runs[0][2] == want
            out["verdicts"] = {v: want.count(v) for v in sorted(set(want))}
    r, b = out["routine"], out["rule_only"]
    out["added_cpu_ms_per_window"] = round(r["cpu_ms_per_window"] - b["cpu_ms_per_window"], 3)
    det = routine_detector(model.routine)
    det.judge(ds.u, ds.y, ds.dt)  # its noise model's moments, as the monitors' warm-up
    ts = []
    for _ in range(a.repeats):
        c0 = time.process_time()
        det.judge(ds.u, ds.y, ds.dt)
        ts.append(time.process_time() - c0)
    out["detect_judge_cpu_ms_per_window"] = round(1e3 * statistics.median(ts) / len(want), 3)
    out["load_average"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
