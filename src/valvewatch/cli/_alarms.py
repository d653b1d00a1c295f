"""``valvewatch alarms``: list the alarms in a store; acknowledge, shelve, suppress one."""

from __future__ import annotations

import argparse
import sys
import textwrap
import time

from ..live import ACTIONS, Store, apply_action, check_valve_name, parse_duration
from ..report import dumps
from ._common import UsageError, ne107_label
from ._output import plural


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "alarms",
        help="list a store's alarms, or acknowledge / shelve one",
        usage=(
            "valvewatch alarms STORE [--json]\n"
            "       valvewatch alarms {ack,unshelve,suppress,unsuppress} STORE VALVE\n"
            "       valvewatch alarms shelve STORE VALVE --for DURATION"
        ),
        description=textwrap.dedent(
            """\
            Without an action: print every alarm in the monitor's store that is not
            in the normal state (ISA-18.2 states: unacknowledged, acknowledged,
            rtn_unacknowledged, latched, shelved, suppressed), with its ISA-18.2
            priority (high, medium, low: the monitor config's), its NE 107 status,
            and the diagnosis journaled when it was raised. With an action: change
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
              valvewatch alarms shelve plant-store FV-101 --for 8h"""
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
    p.set_defaults(func=run)


def _parse(args: argparse.Namespace) -> tuple[str | None, str, str | None]:
    w = list(args.words)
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
                        f"({r['cause'] or ''})"
                    )
                    if r["diagnosis"]:
                        print(f"{'':<12} diagnosis: {r['diagnosis']}")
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


def _all(n: int) -> str:
    """``'all 3 valves'``, ``'1 valve'``: the valves of an alarm-free store."""
    return plural(n, "valve") if n == 1 else f"all {plural(n, 'valve')}"
