"""``valvewatch fleet``: train, detect, simulate and report over a manifest of valves."""

from __future__ import annotations

import argparse
import sys
import textwrap
from typing import Any

from .._words import plural
from ._common import check_output_path, positive_float, positive_int

__all__ = ["add_parser", "run"]


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on this Dask distributed scheduler (tcp://HOST:8786; default: "
        "$DASK_SCHEDULER_ADDRESS, else local worker processes); needs "
        "pip install 'valvewatch[fleet]'",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="local worker processes (default: the cores)",
    )
    p.add_argument(
        "--force", action="store_true", help="run every valve, even those whose outputs are current"
    )


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "fleet",
        help="train and check many valves at once from a manifest (local cores or Dask)",
        description="Train a model per valve, backfill detection over every valve's records, "
        "and see which valves degrade. See 'valvewatch docs fleet'.",
    )
    fs = p.add_subparsers(dest="fleet_command", metavar="COMMAND", parser_class=type(p))
    fs.required = True
    t = fs.add_parser(
        "train",
        help="train one model per valve of MANIFEST",
        description=textwrap.dedent(
            """\
            Train one model per valve (MODELS/VALVE.json, a normal model file), each as
            'valvewatch train' would with the options of its manifest row. Valves run in
            parallel; a failing valve is reported and does not stop the others; a re-run
            skips valves whose model is current. Exit 0 when every valve trained, 1 when
            some failed, 2 for a bad manifest."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    t.add_argument("manifest", metavar="MANIFEST", help="fleet manifest CSV (valve,path,...)")
    t.add_argument("--out", required=True, metavar="MODELS_DIR", help="folder of the models")
    _run_options(t)
    t.set_defaults(func=run)
    d = fs.add_parser(
        "detect",
        help="score every valve of MANIFEST with its model",
        description=textwrap.dedent(
            """\
            Score every valve's whole record with its model; write the windows as one
            Parquet dataset partitioned by valve (RESULTS/windows/valve=NAME/part-0.parquet)
            and RESULTS/summary.parquet, and print the summary. Exit 0 when every valve
            was scored, 1 when some failed, 2 for a bad manifest."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    d.add_argument("manifest", metavar="MANIFEST", help="fleet manifest CSV")
    d.add_argument("--models", required=True, metavar="MODELS_DIR", help="from 'fleet train'")
    d.add_argument("--out", required=True, metavar="RESULTS", help="results folder")
    _run_options(d)
    d.set_defaults(func=run)
    lc = fs.add_parser(
        "loop-check",
        help="check every control loop of a loop MANIFEST (oscillation, stiction, travel)",
        description=textwrap.dedent(
            """\
            Check every loop of a loop manifest (loop,path and the read options of
            'valvewatch loop-check' without their dashes: op-col, pv-col, loop-type ...)
            as 'valvewatch loop-check' would, in parallel; say which loops share an
            oscillation; write RESULTS/loops.parquet, one row per loop, and print a
            table. A loop whose file cannot be read fails alone; a re-run skips loops
            whose file and options did not change. Exit 0 when every loop was checked,
            1 when some failed, 2 for a bad manifest. See 'valvewatch docs loops'."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    lc.add_argument("manifest", metavar="MANIFEST", help="loop manifest CSV (loop,path,...)")
    lc.add_argument("--out", required=True, metavar="RESULTS", help="results folder")
    _run_options(lc)
    lc.set_defaults(func=run)
    s = fs.add_parser(
        "simulate",
        help="make a test plant: N simulated valves, some with incipient faults",
        description="Simulate N valves (parameters drawn in documented ranges), some "
        "developing a friction rise or an input offset at known times; writes "
        "DIR/data/VALVE/day-NNN.parquet, DIR/truth.csv and a ready DIR/manifest.csv.",
    )
    s.add_argument(
        "--valves",
        "--fleet",
        dest="valves",
        type=positive_int,
        required=True,
        metavar="N",
        help="number of valves",
    )
    s.add_argument("--out", required=True, metavar="DIR", help="folder to write")
    s.add_argument(
        "--days", type=positive_float, default=1.0, metavar="D", help="days per valve (default: 1)"
    )
    s.add_argument(
        "--dt", type=positive_float, default=1.0, metavar="S", help="sample time, s (default: 1)"
    )
    s.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default: 0)")
    s.add_argument(
        "--force",
        action="store_true",
        help="write into DIR even when it already holds a manifest.csv (its files are replaced)",
    )
    s.set_defaults(func=run)
    r = fs.add_parser(
        "report",
        help="draw the plant heat map from fleet detect (and fleet loop-check) results",
        description="Valves x time heat map of score / threshold, valves sorted by how "
        "early and how much they degrade, the worst named. With --out FILE.html, one "
        "self-contained HTML page: the heat map and a table of the valves (windows, "
        "faulty %%, first faulty window, alarm, score trend, NE 107 status), sortable by "
        "any column. Loops checked by 'fleet loop-check' into the same folder are ranked "
        "by stiction probability, coloured by verdict, with their own table on the page; "
        "the PNG shows them when the folder holds loops only.",
    )
    r.add_argument(
        "results", metavar="RESULTS", help="folder written by 'fleet detect' or 'fleet loop-check'"
    )
    r.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="file to write: an HTML report if it ends in .html or .htm, else a PNG",
    )
    r.add_argument("--force", action="store_true", help="replace the --out file if it exists")
    r.set_defaults(func=run)


def _info(args: argparse.Namespace, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr, flush=True)


def _manifest(path: str, read: Any = None) -> Any:
    from ..fleet import ManifestError, read_manifest

    try:
        return (read or read_manifest)(path)
    except ManifestError as exc:
        for q in exc.problems:
            print(q.format(path), file=sys.stderr)
        raise


def _fmt_time(t: Any) -> str:
    import pandas as pd

    if t is None or pd.isna(t):
        return "-"
    return pd.Timestamp(t).strftime("%Y-%m-%d %H:%M:%S")


def format_summary(frame: Any) -> str:
    """The printed summary table of ``fleet detect``."""
    lines = [
        f"{'valve':<12} {'windows':>8} {'faulty %':>9} {'first fault':>20} {'alarm':>20} "
        f"{'ratio/day':>10}  NE 107 status"
    ]
    for row in frame.itertuples(index=False):
        if row.state != "done":
            lines.append(f"{row.valve:<12} failed: {row.reason}")
            continue
        ff = row.first_fault_time if row.first_fault_time is not None else None
        first = _fmt_time(ff) if not _nat(ff) else _secs(row.first_fault_time_s)
        alarm = _fmt_time(row.alarm_time) if not _nat(row.alarm_time) else _secs(row.alarm_time_s)
        frac = "-" if _nat(row.faulty_fraction) else f"{100 * row.faulty_fraction:.1f}"
        trend = "-" if _nat(row.ratio_trend_per_day) else f"{row.ratio_trend_per_day:+.3g}"
        lines.append(
            f"{row.valve:<12} {row.windows:>8} {frac:>9} {first:>20} {alarm:>20} {trend:>10}  "
            f"{row.status}"
        )
    return "\n".join(lines)


def _nat(x: Any) -> bool:
    import pandas as pd

    return x is None or bool(pd.isna(x))


def _secs(x: Any) -> str:
    return "-" if _nat(x) else f"{float(x):.0f} s"


def _simulate(args: argparse.Namespace) -> int:
    from ..fleet import simulate_fleet

    truth = simulate_fleet(
        args.valves, args.out, days=args.days, dt=args.dt, rng=args.seed, force=args.force
    )
    k = sum(v.fault is not None for v in truth)
    days = f"{args.days:g} day" + ("" if args.days == 1 else "s")
    print(
        f"wrote {args.out}: {plural(len(truth), 'valve')} x {days} at {args.dt:g} s, "
        f"{k} with a fault (truth.csv), manifest.csv"
    )
    return 0


def _report(args: argparse.Namespace) -> int:
    from ..fleet import write_report

    check_output_path(args.out, force=args.force)
    valves, loops = write_report(args.results, args.out)
    parts = []
    if valves:
        parts.append(f"{plural(len(valves), 'valve')}; worst first: {', '.join(valves[:5])}")
    if loops:
        parts.append(
            f"{plural(len(loops), 'loop')}; most probably sticking first: {', '.join(loops[:5])}"
        )
    print(f"wrote {args.out}: {'; '.join(parts) or 'nothing checked'}")
    return 0


def format_loops(frame: Any) -> str:
    """The printed table of ``fleet loop-check``."""
    lines = [f"{'loop':<16} {'type':<12} {'stiction':<12} {'p':>5} {'S %':>6} {'J %':>6} "
             f"{'period s':>9} {'travel %':>9}  shared with"]  # fmt: skip
    for r in frame.itertuples(index=False):
        if r.state != "done":
            lines.append(f"{r.loop:<16} failed: {r.reason}")
            continue
        size = "-" if _nat(r.size_pct) else f"{r.size_pct:.2f}"
        jump = "-" if _nat(r.slip_jump_pct) else f"{r.slip_jump_pct:.2f}"
        period = f"{r.period_s:.0f}" if bool(r.oscillation) else "-"
        kind = "-" if _nat(r.loop_type) else str(r.loop_type)
        lines.append(
            f"{r.loop:<16} {kind:<12} {r.stiction:<12} {r.probability:>5.2f} {size:>6} "
            f"{jump:>6} {period:>9} {r.travel_pct:>9.1f}  {r.shared_with or '-'}"
        )
    return "\n".join(lines)


def _loop_check(args: argparse.Namespace, scheduler: str | None, progress: Any) -> Any:
    from ..fleet import LoopManifest, fleet_loop_check, loop_frame, read_loop_manifest

    manifest: LoopManifest = _manifest(args.manifest, read_loop_manifest)
    where = f"Dask scheduler {scheduler}" if scheduler else "local worker processes"
    _info(args, f"{plural(len(manifest), 'loop')} from {args.manifest} on {where}")
    res = fleet_loop_check(
        manifest,
        args.out,
        workers=args.workers,
        scheduler=scheduler,
        progress=progress,
        force=args.force,
    )
    print(format_loops(loop_frame(res)))
    return res


def run(args: argparse.Namespace) -> int:
    cmd = args.fleet_command
    if cmd == "simulate":
        return _simulate(args)
    if cmd == "report":
        return _report(args)
    from ..fleet import fleet_detect, fleet_train, resolve_scheduler, summary_frame

    scheduler = resolve_scheduler(args.scheduler)  # a bad address: at once, before reading

    def progress(p: Any) -> None:
        _info(args, p.format())

    if cmd == "loop-check":
        return _summary(args, _loop_check(args, scheduler, progress), "loop")
    manifest = _manifest(args.manifest)
    where = f"Dask scheduler {scheduler}" if scheduler else "local worker processes"
    _info(args, f"{plural(len(manifest), 'valve')} from {args.manifest} on {where}")
    if cmd == "train":
        res = fleet_train(
            manifest,
            args.out,
            workers=args.workers,
            scheduler=scheduler,
            progress=progress,
            force=args.force,
        )
    else:
        res = fleet_detect(
            manifest,
            args.models,
            args.out,
            workers=args.workers,
            scheduler=scheduler,
            progress=progress,
            force=args.force,
        )
        print(format_summary(summary_frame(res)))
    return _summary(args, res, "valve")


def _summary(args: argparse.Namespace, res: Any, noun: str) -> int:
    """Print the failures and the closing line of a fleet run; its exit status."""
    n_fail = len(res.failed)
    for o in res.failed:
        print(f"failed: {o.valve}: {o.reason}", file=sys.stderr)
    done = len(res.outcomes) - n_fail
    skipped = sum(o.state == "skipped" for o in res.outcomes)
    print(
        f"{args.fleet_command}: {done} of {plural(len(res.outcomes), noun)} ok ({skipped} "
        f"current, skipped), {n_fail} failed, {res.samples} samples in {res.seconds:.1f} s; "
        f"wrote {args.out}"
    )
    return 1 if n_fail else 0
