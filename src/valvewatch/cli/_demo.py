"""``valvewatch demo``: the whole job on a simulated valve, with figures and a JSON summary."""

from __future__ import annotations

import argparse
import contextlib
import logging
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .. import report
from .._atomic import atomic_dir, check_writable_target
from .._errors import DataError, ValvewatchError
from .._limits import check_trials
from .._words import plural
from ..data import DEFAULT_INPUT, DEFAULT_OUTPUT, DEFAULT_TIME, write_table
from ..evaluation import DemoResult, run_demo
from ..report import write_json
from ._common import UsageError, even_int, nonneg_int, positive_float, positive_int
from ._output import progress
from ._tables import format_small_faults, format_table1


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
            stderr; the tables to stdout.

            With --live (needs valvewatch[live]): the live path instead, over OPC UA on
            127.0.0.1. A small predictor is trained and calibrated, the simulated
            plant serves --valves valves (V002 develops friction 5 % -> 10 % from
            60 s), the monitor watches them --speed times faster than real time with
            its own OPC UA server, every alarm change is printed as it happens with
            the valve's NE 107 status, each valve's DeviceHealth is read back over
            OPC UA, and everything stops (200 simulated seconds; under a minute).
            Its model, configuration and store go to --out DIR if given, else to a
            temporary folder that is removed."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch demo
              valvewatch demo --out results --seed 3 --trials 1000 --force
              valvewatch demo --live
              valvewatch detect demo-output/model.json demo-output/record-friction.csv"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder for the results (default: demo-output; with --live: a temporary one)",
    )
    p.add_argument(
        "--seed", type=nonneg_int, default=0, metavar="N", help="seed of everything (default: 0)"
    )
    p.add_argument(
        "--trials",
        type=even_int,
        default=1000,
        metavar="N",
        help="scored Table 1 trials per fault, and faulty trials per small fault (default: 1000)",
    )
    p.add_argument("--force", action="store_true", help="write into DIR even if it has files")
    p.add_argument(
        "--live", action="store_true", help="the live path over OPC UA instead (valvewatch[live])"
    )
    p.add_argument(
        "--valves",
        type=positive_int,
        default=4,
        metavar="N",
        help="with --live: valves of the simulated plant, 2..50 (default: 4)",
    )
    p.add_argument(
        "--speed",
        type=positive_float,
        default=20.0,
        metavar="X",
        help="with --live: simulated seconds per wall-clock second (default: 20)",
    )
    p.set_defaults(func=run)


def _check_out_dir(args: argparse.Namespace) -> Path:
    if args.out is None:
        args.out = "demo-output"
    d = Path(args.out)
    check_writable_target(d, folder=True)  # a name too long, a device node ...
    if d.exists() and not d.is_dir():
        raise DataError(f"--out {args.out}: is a file, not a folder")
    if d.is_dir() and any(d.iterdir()) and not args.force:
        raise DataError(
            f"--out {args.out}: the folder is not empty; pass --force to overwrite its files "
            "or choose another folder"
        )
    if not d.parent.is_dir() and str(d.parent) not in ("", "."):
        raise DataError(f"--out {args.out}: the folder '{d.parent}' does not exist")
    return d


def _write_record(path: Path, u: np.ndarray, y: np.ndarray, dt: float) -> None:
    frame = pd.DataFrame(
        {DEFAULT_TIME: np.arange(u.size) * dt, DEFAULT_INPUT: 20.0 + 80.0 * u, DEFAULT_OUTPUT: y}
    )
    write_table(frame, path)


def _write_files(res: DemoResult, d: Path, t_start: float) -> dict[str, str]:
    """Records, model, figures and summary.json into the (temporary) folder ``d``."""
    dt = res.setup.dt
    files: dict[str, str] = {}
    for name, (u, y) in res.healthy.items():
        _write_record(d / f"healthy-{name}.csv", u, y, dt)
        files[f"healthy_{name}"] = f"healthy-{name}.csv"
    res.valve.save(d / "model.json")
    files["model"] = "model.json"
    for det in res.detections:
        _write_record(d / f"record-{det.name}.csv", det.u, det.y, dt)
        files[f"record_{det.name}"] = f"record-{det.name}.csv"
        start_s = det.fault_start * dt if det.faults else None
        png = f"residual-{det.name}.png"
        report.plot_residual_trace(
            det.result, det.y, d / png, dt=dt, title=det.title, fault_start_s=start_s
        )
        files[f"residual_{det.name}"] = png
    report.plot_roc(
        res.small_faults.roc,
        d / "roc-small-faults.png",
        operating_far=0.01,
        title="ROC of the residual-energy statistic, small faults (160-sample windows)",
    )
    report.plot_fig3(res.fig3, d / "fig3.png")
    report.plot_fig5(res.fig5, d / "fig5.png")
    files["roc"], files["fig3"], files["fig5"] = "roc-small-faults.png", "fig3.png", "fig5.png"
    write_json(res.summary(files, time.perf_counter() - t_start), d / "summary.json")
    files["summary"] = "summary.json"
    return files


def run_live(args: argparse.Namespace) -> int:
    """``demo --live``: the live path, its files in --out or a temporary folder."""
    try:
        from ..live import run_live_demo
    except ImportError as exc:
        raise ValvewatchError(
            f"demo --live needs the asyncua package ({exc}); install it with "
            "pip install 'valvewatch[live]'"
        ) from None
    # asyncua logs its connections' comings and goings; the demo prints its own report
    logging.getLogger("asyncua").setLevel(logging.CRITICAL)
    # each diagnosed window's fit is logged by the diagnosis package; the alarm's raise
    # prints its diagnosis, and the store keeps every window's
    logging.getLogger("valvewatch.diagnosis").setLevel(logging.WARNING)
    if not 2 <= args.valves <= 50:
        raise UsageError(f"--valves must be in 2..50 with --live, got {args.valves}")
    with contextlib.ExitStack() as stack:
        if args.out is None:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="valvewatch-")))
        else:
            folder = _check_out_dir(args)
            folder.mkdir(exist_ok=True)
        res = run_live_demo(
            folder, valves=args.valves, speed=args.speed, seed=args.seed,
            say=lambda text: print(text, flush=True),
        )  # fmt: skip
        healthy = [v for v in res.health if v != "V002"]
        false = sorted(set(res.raised) & set(healthy))
        summary = (
            f"V002 raised its alarm {res.raised['V002'] - 60.0:.1f} s after the friction began"
            if "V002" in res.raised
            else "V002 raised no alarm"
        )
        print(
            f"{summary}; {len(healthy) - len(false)} of {len(healthy)} healthy valves raised "
            f"none; {res.simulated_s:.0f} simulated s in {res.wall_s:.1f} s"
        )
        if args.out is not None:
            print(f"next: valvewatch alarms {folder / 'store'}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.live:
        return run_live(args)
    t_start = time.perf_counter()
    check_trials(args.trials, 210, "--trials")  # 160-sample trials after 50 warm-up samples
    out = _check_out_dir(args)
    res = run_demo(seed=args.seed, trials=args.trials, progress=lambda text: progress(args, text))
    print(res.detection_text() + "\n")
    print(format_table1(res.table1) + "\n")
    print(format_small_faults(res.small_faults) + "\n")
    with atomic_dir(out) as tmp:  # an interrupted run leaves no half-written folder
        files = _write_files(res, tmp, t_start)
    print(
        f"wrote {plural(len(files), 'file')} to {out}/ in {time.perf_counter() - t_start:.1f} s: "
        + ", ".join(sorted(files.values()))
    )
    print(f"next: valvewatch detect {out / 'model.json'} {out / 'record-friction.csv'}")
    return 0
