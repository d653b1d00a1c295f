"""``valvewatch alarms``: list the alarms in a store; acknowledge, shelve, suppress one."""

from __future__ import annotations

import argparse
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

from .._atomic import atomic_path
from .._words import plural
from ..live import (
    ACTIONS,
    EXPORT_FORMATS,
    Store,
    apply_action,
    check_valve_name,
    export_text,
    parse_duration,
)
from ..report import dumps
from ._common import UsageError, ne107_label
from ._output import check_output_path


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "alarms",
        help="list a store's alarms, or acknowledge / shelve one",
        usage=(
            "valvewatch alarms STORE [--json]\n"
            "       valvewatch alarms {ack,unshelve,suppress,unsuppress} STORE VALVE\n"
            "       valvewatch alarms shelve STORE VALVE --for DURATION\n"
            "       valvewatch alarms export STORE --format {json,csv} --out FILE [--force]"
        ),
        description=textwrap.dedent(
            """\
            Without an action: print every alarm in the monitor's store that is not
            in the normal state (ISA-18.2 states: unacknowledged, acknowledged,
            rtn_unacknowledged, latched, shelved, suppressed), with its ISA-18.2
            priority (high, medium, low: the monitor config's), its NE 107 status,
            its cause in the valve's words (the diagnosis's condition, or "diagnosis
            coming" while it is made), the recommended action, the estimated onset,
            and the diagnosis. 'export' writes the alarms as notifications for a
            maintenance system (JSON or CSV; fields in: valvewatch docs monitoring). With an
            action: change
            one valve's alarm; the change is journaled with its time and by whom
            (--by), and a running monitor picks it up with its next window.

            actions:
            """
        )
        + "\n".join(f"  {k:<11} {v}" for k, v in ACTIONS.items()),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch alarms plant-store
              valvewatch alarms plant-store --json
              valvewatch alarms ack plant-store FV-101
              valvewatch alarms shelve plant-store FV-101 --for 8h
              valvewatch alarms export plant-store --format csv --out alarms.csv"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("words", nargs="+", metavar="ARGS", help=argparse.SUPPRESS)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--for",
        dest="duration",
        metavar="DURATION",
        help="how long to shelve: 90s, 30m, 8h, 1h30m, 2d (with 'shelve')",
    )
    p.add_argument("--by", default="", metavar="NAME", help="who acts (kept in the journal)")
    p.add_argument(
        "--format", choices=EXPORT_FORMATS, default="json", help="with 'export' (default json)"
    )
    p.add_argument("--out", metavar="FILE", help="with 'export': the file to write")
    p.add_argument("--force", action="store_true", help="with 'export': overwrite FILE")
    p.set_defaults(func=run)


def _parse(args: argparse.Namespace) -> tuple[str | None, str, str | None]:
    w = list(args.words)
    if w[0] == "export":
        if len(w) != 2 or args.out is None:
            raise UsageError("'alarms export' needs STORE and --out FILE")
        return "export", w[1], None
    if args.out is not None or args.force:
        raise UsageError("--out and --force go only with 'export'")
    if w[0] in ACTIONS:
        action = w.pop(0)
        if len(w) != 2:
            raise UsageError(f"'alarms {action}' needs STORE VALVE, got {len(w)} arguments")
        if action == "shelve" and args.duration is None:
            raise UsageError("'alarms shelve' needs --for DURATION (e.g. --for 8h)")
        if action != "shelve" and args.duration is not None:
            raise UsageError(f"--for goes only with 'shelve', not with '{action}'")
        return action, w[0], check_valve_name(w[1])
    if len(w) != 1:
        raise UsageError(
            f"unknown action {w[0]!r}; expected STORE alone or one of {', '.join(ACTIONS)}"
        )
    if args.duration is not None:
        raise UsageError("--for goes only with 'shelve'")
    return None, w[0], None


def run(args: argparse.Namespace) -> int:
    action, path, valve = _parse(args)
    duration = None
    if action == "shelve":
        duration = parse_duration(args.duration)
    if action == "export":
        out = check_output_path(args.out, force=args.force)
        with Store(path) as store:
            rows = store.alarms()
        with atomic_path(out) as tmp:
            Path(tmp).write_text(export_text(rows, args.format))
        print(f"wrote {len(rows)} alarm{'' if len(rows) == 1 else 's'} to {out}", file=sys.stderr)
        return 0
    with Store(path) as store:
        if action is None:
            rows = store.alarms()
            if args.json:
                print(dumps({"alarms": rows}))
            elif not rows:
                print(f"no alarms: {_all(len(store.valves()))} normal")
            else:
                for r in rows:
                    since = r["raised_at"] or r["last_change"] or ""
                    extra = f" until {r['shelved_until']}" if r["shelved_until"] else ""
                    chat = " chattering" if r["chattering"] else ""
                    print(
                        f"{r['valve']:<12} {r['state']:<19}{extra} since {since}  "
                        f"priority {r['priority']}  NE 107: {ne107_label(r['status'])}{chat}  "
                        f"({r['detail'] or ''})"
                    )
                    _details(r)
            return 0
        assert valve is not None
        res = apply_action(store, valve, action, time.time(), duration_s=duration, by=args.by)
        if args.json:
            print(dumps(res.to_dict()))
        elif res.changed:
            for a, b, cause in res.transitions:
                print(f"{valve}: {a} -> {b} ({cause})")
        else:
            print(f"{valve}: alarm is {res.state}; nothing to {action}", file=sys.stderr)
    return 0


def _details(r: dict[str, Any]) -> None:
    """An alarm's cause, action, onset and diagnosis, one indented line each."""
    for key, label in (
        ("cause", "cause"),
        ("action", "action"),
        ("onset", "onset"),
        ("diagnosis", "diagnosis"),
    ):
        if r.get(key) and not (key == "cause" and r["cause"] == r["detail"]):
            print(f"{'':<12} {label}: {r[key]}")


def _all(n: int) -> str:
    """``'all 3 valves'``, ``'1 valve'``: the valves of an alarm-free store."""
    return plural(n, "valve") if n == 1 else f"all {plural(n, 'valve')}"
