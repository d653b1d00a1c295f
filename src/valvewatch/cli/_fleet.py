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
        help="draw the plant heat map from fleet detect results",
        description="Valves x time heat map of score / threshold, valves sorted by how "
        "early and how much they degrade, the worst named. With --out FILE.html, one "
        "self-contained HTML page: the heat map and a table of the valves (windows, "
        "faulty %%, first faulty window, alarm, score trend, NE 107 status), sortable by "
        "any column.",
    )
    r.add_argument("results", metavar="RESULTS", help="folder written by 'fleet detect'")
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


def _manifest(path: str) -> Any:
    from ..fleet import ManifestError, read_manifest

    try:
        return read_manifest(path)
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
    from ..fleet import plot_plant, write_plant_html

    check_output_path(args.out, force=args.force)
    html = args.out.lower().endswith((".html", ".htm"))
    names = (write_plant_html if html else plot_plant)(args.results, args.out)
    print(f"wrote {args.out}: {plural(len(names), 'valve')}; worst first: {', '.join(names[:5])}")
    return 0


def run(args: argparse.Namespace) -> int:
    cmd = args.fleet_command
    if cmd == "simulate":
        return _simulate(args)
    if cmd == "report":
        return _report(args)
    from ..fleet import fleet_detect, fleet_train, resolve_scheduler, summary_frame

    scheduler = resolve_scheduler(args.scheduler)  # a bad address: at once, before reading
    manifest = _manifest(args.manifest)
    where = f"Dask scheduler {scheduler}" if scheduler else "local worker processes"
    _info(args, f"{plural(len(manifest), 'valve')} from {args.manifest} on {where}")

    def progress(p: Any) -> None:
        _info(args, p.format())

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
    n_fail = len(res.failed)
    for o in res.failed:
        print(f"failed: {o.valve}: {o.reason}", file=sys.stderr)
    done = len(res.outcomes) - n_fail
    skipped = sum(o.state == "skipped" for o in res.outcomes)
    print(
        f"{cmd}: {done} of {plural(len(res.outcomes), 'valve')} ok ({skipped} "
        f"current, skipped), {n_fail} failed, {res.samples} samples in {res.seconds:.1f} s; "
        f"wrote {args.out}"
    )
    return 1 if n_fail else 0
