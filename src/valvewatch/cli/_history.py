"""``valvewatch history``: the window verdicts kept in a monitor's store."""

from __future__ import annotations

import argparse
import sys
import textwrap
import time
from collections.abc import Hashable, Mapping
from typing import Any

import pandas as pd

from .._errors import DataError, ParameterError
from .._words import plural
from ..live import WINDOW_COLUMNS, Store, check_valve_name, parse_time
from ..report import dumps
from ._common import ne107_label

#: Fields of each window in ``--json`` and columns of ``--csv``, in order.
FIELDS = ("valve", *WINDOW_COLUMNS)


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "history",
        help="print the window verdicts kept in a monitor's store",
        description=textwrap.dedent(
            """\
            Print the verdict on every window the monitor judged (of one valve or
            all): wall-clock start and end (UTC), score and threshold, rms residual
            in %% of stroke, faulty or not, and the NE 107 status, oldest first; a
            faulty window also its diagnosis (diagnosis_fault, diagnosis_size,
            diagnosis_unit, and the diagnosis in words)."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch history plant-store FV-101 --since 2h
              valvewatch history plant-store --since 2026-12-15T06:00 --csv > day.csv
              valvewatch history plant-store FV-101 --json
              valvewatch history plant-store --compact

            --compact merges each finished day's window files of a valve into one
            (the monitor does it itself at start and at every UTC day rollover);
            safe while the monitor runs and others read the store."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("store", metavar="STORE", help="the monitor's store directory")
    p.add_argument("valve", nargs="?", metavar="VALVE", help="one valve (default: all)")
    p.add_argument(
        "--since",
        metavar="T",
        help="from this time: ISO 8601 (UTC unless it has an offset) or a duration ago (2h)",
    )
    p.add_argument("--until", metavar="T", help="before this time (same forms as --since)")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help='print {"windows": [...]}')
    fmt.add_argument("--csv", action="store_true", help="print CSV with a header")
    fmt.add_argument(
        "--compact",
        action="store_true",
        help="merge the window files of each finished valve-day into one, then exit",
    )
    p.add_argument(
        "--before",
        metavar="DAY",
        help="with --compact: the days before this UTC day, YYYY-MM-DD (default: today)",
    )
    p.set_defaults(func=run)


def _compact(args: argparse.Namespace) -> int:
    import datetime as _dt

    if args.before is not None:
        try:
            _dt.date.fromisoformat(args.before)
        except ValueError:
            raise ParameterError(
                f"--before must be a day as YYYY-MM-DD, got {args.before!r}"
            ) from None
    with Store(args.store) as store:
        valves = None if args.valve is None else [args.valve]
        if args.valve is not None and check_valve_name(args.valve) not in store.valves():
            known = ", ".join(store.valves()) or "none"
            raise DataError(f"store {args.store} has no valve {args.valve!r} (valves: {known})")
        done = store.compact(valves, before=args.before, wait=True)
    assert done is not None  # waited for the lock
    if not done:
        print("nothing to compact")
    for c in done:
        print(
            f"{c.valve} {c.day}: {plural(c.parts, 'file')} into one ({plural(c.windows, 'window')})"
        )
    return 0


def _iso(s: pd.Series) -> list[str]:
    return [t.isoformat(timespec="microseconds") for t in s]


def _diagnosis(r: Mapping[Hashable, Any]) -> str:
    """A faulty window's top hypothesis, short (``  friction 9.7 % of stroke``)."""
    fault, size, unit = r["diagnosis_fault"], r["diagnosis_size"], r["diagnosis_unit"]
    if not isinstance(fault, str):
        return "  (not diagnosed)"
    if isinstance(size, float) and size == size:
        return f"  {fault} {size:.3g} {unit or ''}".rstrip()
    return f"  {fault}"


def run(args: argparse.Namespace) -> int:
    if args.compact:
        return _compact(args)
    if args.before is not None:
        raise ParameterError("--before goes with --compact")
    now = time.time()
    since = None if args.since is None else parse_time(args.since, now)
    until = None if args.until is None else parse_time(args.until, now)
    with Store(args.store) as store:
        if args.valve is not None and check_valve_name(args.valve) not in store.valves():
            known = ", ".join(store.valves()) or "none"
            raise DataError(f"store {args.store} has no valve {args.valve!r} (valves: {known})")
        df = store.history(args.valve, since=since, until=until)
    df = df[list(FIELDS)].copy()
    df["start_time"] = _iso(df["start_time"])
    df["end_time"] = _iso(df["end_time"])
    if args.json:
        print(dumps({"windows": df.to_dict(orient="records")}))
    elif args.csv:
        df.to_csv(sys.stdout, index=False)
    elif df.empty:
        print("no windows")
    else:
        print(
            f"{'valve':<12} {'window end (UTC)':<19}  {'score':>15} / {'threshold':<9} "
            f"{'rms, % stroke':<14}{'verdict':<6} NE 107 status then"
        )
        for r in df.to_dict(orient="records"):
            # a window not judged (its verdict a reason) says so, not "ok"
            flag = "FAULTY" if r["faulty"] else "ok" if r["verdict"] == "normal" else r["verdict"]
            diag = _diagnosis(r) if r["faulty"] else ""
            print(
                f"{r['valve']:<12} {str(r['end_time'])[:19]}  score {r['score']:9.4g} / "
                f"{r['threshold']:<9.4g} rms {r['residual_rms_pct']:6.3f} %  {flag:<6} "
                f"{ne107_label(r['status'])}{diag}"
            )
    return 0
