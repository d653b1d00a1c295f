"""Detection on routine operating data: the paper's valve inside a PI loop, as recorded.

For each condition (below) and seed: one hour of normal closed-loop operation (FOPDT process,
gain 1, 30 s, dead time 2 s, PI tuned by SIMC, setpoint steps every 120-300 s, a bounded
random-walk load, position noise 0.2 % of stroke) trains every method; fresh healthy records
test the false alarms (one hour with another seed, and six short records of 10 and 30
minutes that start elsewhere in the operating range, setpoint 30..70 %, with the friction
drifted by -0.5, 0 or +0.5 % of stroke); one hour per fault tests the detection (the fault
present from the start, the same seed for every fault). Windows of 160 samples.

Methods, in the same run:

* ``physical``: :class:`valvewatch.diagnosis.PhysicalDetector` (the identified physical
  model's residual, per-window thresholds, the five verdicts); its detection rate of a fault
  is over the windows judged that can show that fault (and over all windows, ``_all``), and
  its diagnosis is :func:`valvewatch.diagnosis.diagnose_record` of the flagged windows;
* ``today``: ``valvewatch train`` and ``valvewatch detect`` with every option at its default
  (the neural predictor and its tolerance threshold), through the command line in-process
  (``--no-neural`` leaves it out: it takes about two minutes per hour of 0.1 s data);
* ``travel_deviation``: a smart positioner's travel-deviation alert, |input - position| held
  above a limit for 5 s, the limit calibrated on the healthy hour (the 99 % order statistic of
  its windows' sustained deviation);
* ``arx``: a linear ARX model (2 output and 2 input lags and a constant, least squares on
  the healthy hour) run free from the first two measured positions, its residual energy
  against the 99 % order statistic of the healthy hour's windows.

Prints one JSON object (every number, per seed) and then a table of the medians and worst
seeds, and a list of the issue's targets with pass or fail.

Usage: python benchmarks/bench_routine_data.py [--seeds 0-2] [--conditions dt0.1,dt1,...]
       [--no-neural] [--out results.json]
       python benchmarks/bench_routine_data.py --damadics OneHourTestData_ExampleII.csv
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from valvewatch.closedloop import (
    Historian,
    LoadDisturbance,
    SetpointSchedule,
    paper_valve,
    simulate_loop,
)
from valvewatch.diagnosis import FaultTarget, PhysicalDetector
from valvewatch.valve import FaultSpec, ValveParams

WINDOW = 160
ALPHA = 0.01
NOISE = 0.002


@dataclass(frozen=True)
class Condition:
    """One row of the issue's table: the loop's step, the historian, the setpoint's pace."""

    dt: float
    historian: dict[str, Any] = field(default_factory=dict)
    every_s: tuple[float, float] = (120.0, 300.0)
    hours: float = 1.0
    text: str = ""


CONDITIONS = {
    "dt0.1": Condition(0.1, text="closed loop, dt 0.1 s"),
    "dt1": Condition(1.0, text="closed loop, dt 1 s (controller scan and record)"),
    "low": Condition(
        0.1, every_s=(1200.0, 2400.0), text="low excitation (setpoint every 20-40 min)"
    ),
    "q0.1": Condition(0.1, {"quantum": 0.001}, text="position quantised to 0.1 %"),
    "q0.5": Condition(0.1, {"quantum": 0.005}, text="position quantised to 0.5 %"),
    "spikes": Condition(0.1, {"spike_fraction": 0.01}, text="1 % position spikes (2-10 %)"),
    "frozen": Condition(0.1, {"frozen_per_hour": 1.0}, text="a frozen 30 s stretch per hour"),
    "hist10": Condition(
        1.0,
        {"sample_s": 10.0},
        hours=10.0,
        text="historian every 10 s (hold) of a 1 s loop, 10 h to train",
    ),
}

#: The smallest fault of each row, as the detector's targets (its can-show per fault).
TARGET_OF = {
    "friction 5->7 %": FaultTarget("friction", 0.02, "friction 5->7 %"),
    "friction 5->10 %": FaultTarget("friction", 0.05, "friction 5->10 %"),
    "-3 kPa": FaultTarget("pressure_offset", -3.0 / 80.0, "-3 kPa"),
    "-5 kPa": FaultTarget("pressure_offset", -5.0 / 80.0, "-5 kPa"),
    "stroke 2->3 s": FaultTarget("stroke_time", 1.5, "stroke 2->3 s"),
    "Tc 1->2 s": FaultTarget("time_constant", 2.0, "Tc 1->2 s"),
}

FAULTS = {
    "friction 5->7 %": ("friction", ValveParams(), [FaultSpec("friction", 0.07)]),
    "friction 5->10 %": ("friction", ValveParams(), [FaultSpec("friction", 0.10)]),
    "-3 kPa": ("pressure_offset", ValveParams(), [FaultSpec("pressure_offset", -3.0)]),
    "-5 kPa": ("pressure_offset", ValveParams(), [FaultSpec("pressure_offset", -5.0)]),
    "stroke 2->3 s": ("stroke_time", ValveParams(stroke_time_s=3.0), []),
    "Tc 1->2 s": ("time_constant", ValveParams(time_constant_s=2.0), []),
}


def _record(
    cond: Condition,
    seed: int,
    params: ValveParams,
    faults: list[FaultSpec],
    hours: float,
    start: float = 50.0,
) -> Any:
    hist = Historian(position_noise_std=NOISE, **cond.historian)
    return simulate_loop(
        3600.0 * hours,
        dt=cond.dt,
        valve=paper_valve(params, faults),
        setpoint=SetpointSchedule(start=start, interval_s=cond.every_s),
        load=LoadDisturbance(walk_std=0.1),
        historian=hist,
        rng=seed,
    )


def _healthy_tests(cond: Condition, seed: int) -> list[Any]:
    out = [_record(cond, 1000 * seed + 2, ValveParams(), [], cond.hours)]
    for i in range(6):
        drift = (-0.005, 0.0, 0.005)[i % 3]
        minutes = (10.0, 30.0)[i % 2]
        out.append(
            _record(
                cond,
                1000 * seed + 10 + i,
                ValveParams(friction=0.05 + drift),
                [],
                cond.hours * minutes / 60.0,
                start=30.0 + 8.0 * i,
            )
        )
    return out


# --- baselines -------------------------------------------------------------------------------


def _windows(n: int) -> np.ndarray:
    starts = np.arange(0, n - WINDOW + 1, WINDOW)
    return np.stack([starts, starts + WINDOW], axis=1)


def _order_statistic(scores: np.ndarray) -> float:
    s = np.sort(scores)
    k = math.ceil((s.size + 1) * (1 - ALPHA))
    return float(s[min(k, s.size) - 1])


def _deviation_scores(rec: Any, hold: int) -> np.ndarray:
    dev = np.abs(rec.u - rec.y)
    view = np.lib.stride_tricks.sliding_window_view(dev, hold)
    sustained = np.r_[np.zeros(hold - 1), view.min(axis=1)]
    return np.array([sustained[a:b].max() for a, b in _windows(rec.u.size)])


class TravelDeviation:
    """A positioner's travel-deviation alert with its limit calibrated on healthy data."""

    def __init__(self, train: Any) -> None:
        self.hold = max(1, round(5.0 / train.dt))
        self.limit = _order_statistic(_deviation_scores(train, self.hold))

    def faulty(self, rec: Any) -> np.ndarray:
        return _deviation_scores(rec, self.hold) > self.limit


class FreeRunArx:
    """ARX(2, 2) with a constant, least squares, run free; its residual energy per window."""

    def __init__(self, train: Any) -> None:
        u, y = train.u, train.y
        X = np.column_stack([y[1:-1], y[:-2], u[1:-1], u[:-2], np.ones(y.size - 2)])
        self.theta = np.linalg.lstsq(X, y[2:], rcond=None)[0]
        self.threshold = _order_statistic(self._energies(train))

    def _energies(self, rec: Any) -> np.ndarray:
        a1, a2, b1, b2, c = self.theta
        u, y = rec.u, rec.y
        yh = np.empty_like(y)
        yh[:2] = y[:2]
        for k in range(2, y.size):
            yh[k] = a1 * yh[k - 1] + a2 * yh[k - 2] + b1 * u[k - 1] + b2 * u[k - 2] + c
        r = y - yh
        return np.array([float(r[a:b] @ r[a:b]) for a, b in _windows(y.size)])

    def faulty(self, rec: Any) -> np.ndarray:
        return self._energies(rec) > self.threshold


class Today:
    """``valvewatch train`` and ``detect`` at their defaults, through main() in-process."""

    def __init__(self, train: Any, folder: str) -> None:
        from valvewatch.cli import main

        self.folder, self.main = folder, main
        path = self._csv(train, "train")
        self.model = os.path.join(folder, "model.json")
        with contextlib.redirect_stdout(io.StringIO()) as out:
            code = main(["train", path, "--out", self.model, "--force", "-q"])
        if code != 0:
            raise RuntimeError(f"train failed ({code}): {out.getvalue()[-500:]}")
        info = json.load(open(self.model))
        self.fit = (info.get("training") or {}).get("validation_fit_pct")

    def _csv(self, rec: Any, name: str) -> str:
        path = os.path.join(self.folder, f"{name}.csv")
        rec.to_frame().to_csv(path, index=False, float_format="%.10g")
        return path

    def faulty(self, rec: Any) -> np.ndarray:
        path = self._csv(rec, "test")
        with contextlib.redirect_stdout(io.StringIO()) as out:
            code = self.main(["detect", self.model, path, "--json", "-q"])
        if code != 0:
            return np.zeros(0, bool)
        return np.array([w["faulty"] for w in json.loads(out.getvalue())["windows"]], bool)


# --- the new detector and its diagnosis ------------------------------------------------------


def _diagnosis_first(det: PhysicalDetector, rec: Any, j: Any) -> tuple[str, list[str]] | None:
    """The fault the diagnosis names first, and the group it cannot tell apart from it."""
    d = det.diagnose(rec.u, rec.y, rec.dt, j)
    return None if d is None else (d.best.fault, list(d.group))


def _physical(det: PhysicalDetector, rec: Any, fault: str | None) -> dict[str, Any]:
    j = det.judge(rec.u, rec.y, rec.dt)
    w = j.windows
    out: dict[str, Any] = {
        "windows": len(w.verdict),
        "faulty": int(w.faulty.sum()),
        "judged_fraction": float(w.judged.mean()),
        "verdicts": w.summary()["verdicts"],
    }
    if fault is not None:
        can = w.can_show[fault] & w.judged
        out["can_show"] = int(can.sum())
        out["detected_of_can_show"] = float(w.faulty[can].mean()) if can.any() else None
        out["diagnosis"] = _diagnosis_first(det, rec, j)
    return out


def _rate(flags: np.ndarray) -> float | None:
    return float(flags.mean()) if flags.size else None


def _one(cond: Condition, seed: int, neural: bool) -> dict[str, Any]:
    """Every method on one condition and seed."""
    train = _record(cond, 1000 * seed + 1, ValveParams(), [], cond.hours)
    t0 = time.process_time()
    targets = tuple(TARGET_OF.values())
    det = PhysicalDetector.train(train.u, train.y, train.dt, targets=targets)
    res: dict[str, Any] = {
        "seed": seed,
        "physical_train_cpu_s": time.process_time() - t0,
        "physical_fit": det.fit.describe(),
        "threshold_scale": det.threshold_scale,
        "input_advance": det.input_advance,
    }
    baselines: dict[str, Any] = {
        "travel_deviation": TravelDeviation(train),
        "arx": FreeRunArx(train),
    }
    with tempfile.TemporaryDirectory() as folder:
        if neural:
            t0 = time.process_time()
            baselines["today"] = Today(train, folder)
            res["today_train_cpu_s"] = time.process_time() - t0
            res["today_fit_pct"] = baselines["today"].fit
        healthy = _healthy_tests(cond, seed)
        res["healthy"] = {"physical": [_physical(det, r, None) for r in healthy]}
        for name, m in baselines.items():
            flags = [m.faulty(r) for r in healthy]
            res["healthy"][name] = [{"windows": int(f.size), "faulty": int(f.sum())} for f in flags]
        res["faults"] = {}
        for fname, (_, params, faults) in FAULTS.items():
            rec = _record(cond, 1000 * seed + 3, params, faults, cond.hours)
            entry = {"physical": _physical(det, rec, fname)}
            for name, m in baselines.items():
                entry[name] = {"detected": _rate(m.faulty(rec))}
            entry["physical"]["detected_all"] = entry["physical"]["faulty"] / max(
                1, entry["physical"]["windows"]
            )
            res["faults"][fname] = entry
    return res


def _fa(items: list[dict[str, Any]]) -> float:
    return sum(i["faulty"] for i in items) / max(1, sum(i["windows"] for i in items))


def _summary(cond_runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per method: false alarms (each seed) and detection per fault (each seed)."""
    methods = list(cond_runs[0]["healthy"])
    out: dict[str, Any] = {}
    for m in methods:
        fa = [_fa(r["healthy"][m]) for r in cond_runs]
        det: dict[str, list[Any]] = {}
        for f in FAULTS:
            e = [r["faults"][f][m] for r in cond_runs]
            det[f] = [x["detected_of_can_show"] if m == "physical" else x["detected"] for x in e]
            if m == "physical":
                det[f + " (all windows)"] = [x["detected_all"] for x in e]
                det[f + " (can show)"] = [x["can_show"] for x in e]
                det[f + " (diagnosis)"] = [x["diagnosis"] for x in e]
        out[m] = {"false_alarms": fa, "detection": det}
    phys = [x for r in cond_runs for x in r["healthy"]["physical"][:1]]
    phys += [r["faults"][f]["physical"] for r in cond_runs for f in FAULTS]
    out["physical"]["judged_fraction"] = [x["judged_fraction"] for x in phys]
    return out


def _pct(values: list[Any]) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    med, low = float(np.median(v)), float(np.min(v))
    return f"{100 * med:.0f}" + (f" ({100 * low:.0f})" if len(v) > 1 and low < med else "")


def _table(summary: dict[str, Any]) -> str:
    head = ["condition", "method", "false alarms at 1 % (worst)", *FAULTS, "judged"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cname, s in summary.items():
        for m in ("physical", "today", "travel_deviation", "arx"):
            if m not in s:
                continue
            fa = s[m]["false_alarms"]
            cells = [cname, m, f"{100 * float(np.median(fa)):.1f} ({100 * max(fa):.1f})"]
            cells += [_pct(s[m]["detection"][f]) for f in FAULTS]
            cells.append(_pct(s[m]["judged_fraction"]) if m == "physical" else "100")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


TARGETS = {
    "friction 5->7 %": 0.90,
    "friction 5->10 %": 0.99,
    "-3 kPa": 0.95,
    "-5 kPa": 0.99,
    "stroke 2->3 s": 0.90,
    "Tc 1->2 s": 0.90,
}


def _targets(summary: dict[str, Any]) -> list[str]:
    out = []
    for cname, s in summary.items():
        p = s["physical"]
        worst = max(p["false_alarms"])
        out.append(
            f"{'PASS' if worst <= 0.02 else 'FAIL'} {cname}: false alarms <= 2 % "
            f"(worst seed {100 * worst:.2f} %)"
        )
        if cname in ("dt0.1", "dt1"):
            for f, t in TARGETS.items():
                v = [x for x in p["detection"][f] if x is not None]
                ok = bool(v) and min(v) >= t
                shown = ", ".join(f"{100 * x:.1f}" for x in v) or "no window can show it"
                out.append(
                    f"{'PASS' if ok else 'FAIL'} {cname}: {f} >= {100 * t:.0f} % of the "
                    f"windows that can show it (each seed: {shown})"
                )
            names = [(f, d) for f in FAULTS for d in p["detection"][f + " (diagnosis)"]]
            flagged = [(f, d) for f, d in names if d is not None]
            right = sum(d[0] == FAULTS[f][0] for f, d in flagged)
            grouped = sum(FAULTS[f][0] in d[1] for f, d in flagged)
            share = right / max(1, len(flagged))
            out.append(
                f"{'PASS' if share >= 0.9 else 'FAIL'} {cname}: diagnosis names the right "
                f"fault first in {right} of {len(flagged)} flagged faulty records (first or "
                f"among those the record cannot tell apart from the first: {grouped})"
            )
        if cname != "low":
            j = min(p["judged_fraction"])
            out.append(
                f"{'PASS' if j >= 0.8 else 'FAIL'} {cname}: >= 80 % of windows judged "
                f"(lowest record {100 * j:.0f} %)"
            )
        for b in ("travel_deviation", "arx"):
            fa_b = float(np.median(s[b]["false_alarms"]))
            raw, net = [], []
            for f in FAULTS:
                mine = np.median([x or 0 for x in p["detection"][f + " (all windows)"]])
                theirs = np.median([x or 0 for x in s[b]["detection"][f]])
                if mine < theirs:
                    raw.append(f)
                    if theirs > fa_b:
                        net.append(f)
            out.append(
                f"{'PASS' if not raw else 'FAIL'} {cname}: not below {b} on any fault (all "
                f"windows, median over seeds){': ' + ', '.join(raw) if raw else ''}"
                + (
                    f"; of those, above its own false-alarm rate ({100 * fa_b:.1f} %): "
                    f"{', '.join(net) or 'none'}"
                    if raw
                    else ""
                )
            )
    return out


def _damadics(path: str) -> dict[str, Any]:
    """The physical detector on the real DAMADICS hour: trained on the first half."""
    import pandas as pd

    df = pd.read_csv(path)
    u = df["LC74_20CV_pct"].to_numpy() / 100.0
    y = df["LC74_20X_pct"].to_numpy() / 100.0
    det = PhysicalDetector.train(u[:1800], y[:1800], 1.0, input_range_kpa=(0.0, 100.0),
                                 input_unit="%")  # fmt: skip
    out: dict[str, Any] = {"fit": det.fit.describe(), "threshold_scale": det.threshold_scale}
    for name, (a, b) in {"training half": (0, 1800), "fresh half": (1800, 3600)}.items():
        out[name] = det.judge(u[a:b], y[a:b], 1.0).summary()
    return out


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(x) for x in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", default="0-2")
    ap.add_argument("--conditions", default=",".join(CONDITIONS))
    ap.add_argument("--no-neural", action="store_true")
    ap.add_argument("--out", default=None, help="also write the JSON here")
    ap.add_argument(
        "--damadics",
        default=None,
        metavar="CSV",
        help="only the real DAMADICS hour (OneHourTestData_ExampleII.csv)",
    )
    a = ap.parse_args()
    if a.damadics:
        print(json.dumps(_damadics(a.damadics), indent=1, default=float))
        return
    runs: dict[str, list[dict[str, Any]]] = {}
    t0 = time.time()
    for cname in a.conditions.split(","):
        cond = CONDITIONS[cname]
        runs[cname] = []
        for seed in _seeds(a.seeds):
            runs[cname].append(_one(cond, seed, not a.no_neural))
            print(
                f"{cname} seed {seed} done ({time.time() - t0:.0f} s)", file=sys.stderr, flush=True
            )
    summary = {c: _summary(r) for c, r in runs.items()}
    result = {
        "conditions": {c: CONDITIONS[c].text for c in runs},
        "seeds": _seeds(a.seeds),
        "window": WINDOW,
        "false_alarm_rate": ALPHA,
        "runs": runs,
        "summary": summary,
        "targets": _targets(summary),
        "load_average": os.getloadavg(),
        "wall_s": time.time() - t0,
    }
    text = json.dumps(result, indent=1, default=float)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text)
    print(text)
    print()
    print(_table(summary))
    print()
    print("\n".join(result["targets"]))


if __name__ == "__main__":
    main()
