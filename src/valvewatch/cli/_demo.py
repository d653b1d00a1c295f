"""``valvewatch demo``: the whole job on a simulated valve, with figures and a JSON summary."""

from __future__ import annotations

import argparse
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import report
from .._errors import DataError
from ..data import DEFAULT_INPUT, DEFAULT_OUTPUT, DEFAULT_TIME, write_table
from ..detection import calibrate_one_class_rule, detect, detector_config
from ..evaluation import (
    DEFAULT_NOISE_STD,
    TAG_DEMO,
    PaperSetup,
    fig3_data,
    fig5_data,
    small_faults,
    streams,
    table1,
)
from ..excitation import band_limited_uniform
from ..model import NarxPredictor
from ..report import write_json
from ..valve import FaultSpec, simulate
from ._common import info, nonneg_int
from ._reproduce import _even, format_small_faults, format_table1

STEPS = 6


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "demo",
        help="the whole job on a simulated valve: train, detect, Table 1, figures",
        description=textwrap.dedent(
            """\
            Run valvewatch end to end on the paper's simulated valve (Ts 2 s, Tc 1 s,
            friction 5 %, dt 0.1 s, position noise std 0.002): simulate healthy
            training data, train the neural predictor, calibrate the one-class
            detector on separate healthy data, detect on a healthy record and on two
            records that develop a fault half-way, reproduce Table 1 and the
            small-fault study, and write the records, the model, the figures (Fig. 3,
            Fig. 5, residual traces, ROC) and summary.json into DIR. Progress goes to
            stderr; the tables to stdout."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch demo
              valvewatch demo --out results --seed 3 --trials 1000 --force
              valvewatch detect demo-output/model.json demo-output/record-friction.csv"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--out",
        default="demo-output",
        metavar="DIR",
        help="folder for the results (default: demo-output)",
    )
    p.add_argument(
        "--seed", type=nonneg_int, default=0, metavar="N", help="seed of everything (default: 0)"
    )
    p.add_argument(
        "--trials",
        type=_even,
        default=1000,
        metavar="N",
        help="scored Table 1 trials per fault, and faulty trials per small fault (default: 1000)",
    )
    p.add_argument("--force", action="store_true", help="write into DIR even if it has files")
    p.set_defaults(func=run)


def _out_dir(args: argparse.Namespace) -> Path:
    d = Path(args.out)
    if d.exists() and not d.is_dir():
        raise DataError(f"--out {args.out}: is a file, not a folder")
    if d.is_dir() and any(d.iterdir()) and not args.force:
        raise DataError(
            f"--out {args.out}: the folder is not empty; pass --force to overwrite its files "
            "or choose another folder"
        )
    if not d.parent.is_dir() and str(d.parent) not in ("", "."):
        raise DataError(f"--out {args.out}: the folder '{d.parent}' does not exist")
    d.mkdir(exist_ok=True)
    return d


def _write_record(path: Path, u: np.ndarray, y: np.ndarray, dt: float) -> None:
    frame = pd.DataFrame(
        {DEFAULT_TIME: np.arange(u.size) * dt, DEFAULT_INPUT: 20.0 + 80.0 * u, DEFAULT_OUTPUT: y}
    )
    write_table(frame, path)


def run(args: argparse.Namespace) -> int:
    t_start = time.perf_counter()
    out = _out_dir(args)
    setup = PaperSetup()
    p, dt, noise = setup.params, setup.dt, DEFAULT_NOISE_STD
    g = streams(args.seed, 6, TAG_DEMO)
    say = lambda text: info(args, text)  # noqa: E731
    files: dict[str, str] = {}

    def step(i: int, text: str) -> None:
        say(f"[{i}/{STEPS}] {text} ({time.perf_counter() - t_start:.1f} s)")

    # 1. healthy data
    step(1, "simulating healthy training, validation and calibration records")
    recs: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name, n, gi in (
        ("train", 3000, g[0]),
        ("validation", 3000, g[1]),
        ("calibration", 6000, g[2]),
    ):
        u = band_limited_uniform(n, rng=gi)
        recs[name] = (u, simulate(u, p, dt=dt, noise_std=noise, rng=gi))
    for name in ("train", "validation"):
        path = out / f"healthy-{name}.csv"
        _write_record(path, *recs[name], dt)
        files[f"healthy_{name}"] = path.name

    # 2. train and calibrate
    step(2, "training the neural predictor (analysis, cross-validated synthesis, LM)")
    t0 = time.perf_counter()
    model = NarxPredictor(na=1, nb=1, n_sigmoids="auto", rng=args.seed, progress=say).fit(
        recs["train"][0], recs["train"][1], u_val=recs["validation"][0], y_val=recs["validation"][1]
    )
    train_s = time.perf_counter() - t0
    assert model.fit_result_ is not None  # set by fit
    nrmse = model.fit_result_.validation_nrmse  # over the predicted validation samples
    say(
        f"      {model.n_sigmoids_} sigmoid units, validation free-run NRMSE {nrmse:.4f}, "
        f"{train_s:.1f} s"
    )
    rule = calibrate_one_class_rule(model, *recs["calibration"], false_alarm_rate=0.01)
    model.detector_ = detector_config(
        rule,
        window=setup.window,
        calibration_step=rule.calibration_step_,
        dt=dt,
        calibration_samples=recs["calibration"][0].size,
    )
    model.save(out / "model.json")
    files["model"] = "model.json"
    assert rule.calibration_ is not None
    say(
        f"      one-class rule: E_r > {rule.threshold_:.4g} over 160 samples, 1 % false alarms, "
        f"calibrated on {rule.calibration_.n} windows of a separate healthy record"
    )

    # 3. detection on records
    step(3, "detecting on a healthy record and two records that develop a fault at 160 s")
    n_rec, start = 3200, 1600
    cases = {
        "healthy": (),
        "friction": (FaultSpec("friction", 0.10, start_sample=start),),
        "offset": (FaultSpec("pressure_offset", -2.0, start_sample=start),),
    }
    titles = {
        "healthy": "healthy valve",
        "friction": "friction 5 % -> 10 % from 160 s",
        "offset": "-2 kPa input offset from 160 s",
    }
    detections: dict[str, Any] = {}
    lines = ["Detection on 320 s records (20 windows of 160 samples, one-class rule at 1 %):"]
    for name, faults in cases.items():
        u = band_limited_uniform(n_rec, rng=g[3])
        y = simulate(u, p, dt=dt, faults=faults, noise_std=noise, rng=g[3])
        path = out / f"record-{name}.csv"
        _write_record(path, u, y, dt)
        files[f"record_{name}"] = path.name
        res = detect(model, u, y, rule, window=setup.window)
        png = out / f"residual-{name}.png"
        report.plot_residual_trace(
            res, y, png, dt=dt, title=titles[name], fault_start_s=start * dt if faults else None
        )
        files[f"residual_{name}"] = png.name
        s = res.summary()
        before = int(res.faulty[res.energies.end <= start].sum())
        after = int(res.faulty[res.energies.start >= start].sum())
        n_before = int(np.sum(res.energies.end <= start))
        n_after = int(np.sum(res.energies.start >= start))
        detections[name] = {
            "title": titles[name],
            "faults": [f.describe() for f in faults],
            "summary": s,
            "faulty_windows_before_160_s": before,
            "faulty_windows_after_160_s": after,
        }
        lines.append(
            f"  {titles[name]:<34} faulty windows: {before}/{n_before} before 160 s, "
            f"{after}/{n_after} after"
        )
    print("\n".join(lines) + "\n")

    # 4. Table 1
    step(4, f"Table 1: {args.trials} trials per fault")
    pinfo = {
        "n_sigmoids": model.n_sigmoids_,
        "validation_nrmse": nrmse,
        "train_time_s": train_s,
        "seed": args.seed,
    }
    t1 = table1(model, trials=args.trials, seed=args.seed, predictor_info=pinfo)
    print(format_table1(t1) + "\n")

    # 5. small faults and ROC
    step(5, f"small faults: {args.trials} faulty trials each, false-alarm check on 5000 windows")
    sf = small_faults(model, trials=args.trials, seed=args.seed, predictor_info=pinfo)
    print(format_small_faults(sf) + "\n")
    report.plot_roc(
        sf.roc,
        out / "roc-small-faults.png",
        operating_far=0.01,
        title="ROC of the residual-energy statistic, small faults (160-sample windows)",
    )
    files["roc"] = "roc-small-faults.png"

    # 6. figures and summary
    step(6, "figures (Fig. 3, Fig. 5) and summary.json")
    report.plot_fig3(fig3_data(model, seed=args.seed), out / "fig3.png")
    report.plot_fig5(fig5_data(model, seed=args.seed), out / "fig5.png")
    files["fig3"], files["fig5"] = "fig3.png", "fig5.png"
    summary = {
        "seed": args.seed,
        "setup": setup.describe(),
        "predictor": {**pinfo, "cv_curve": model.cv_curve_},
        "detector": model.detector_,
        "detection": detections,
        "table1": t1.to_dict(),
        "small_faults": sf.to_dict(),
        "files": files,
        "elapsed_s": time.perf_counter() - t_start,
    }
    write_json(summary, out / "summary.json")
    files["summary"] = "summary.json"
    print(
        f"wrote {len(files)} files to {out}/ in {time.perf_counter() - t_start:.1f} s: "
        + ", ".join(sorted(files.values()))
    )
    print(f"next: valvewatch detect {out / 'model.json'} {out / 'record-friction.csv'}")
    return 0
