"""``valvewatch serve``: the web dashboard over a monitor's store (needs valvewatch[web])."""

from __future__ import annotations

import argparse
import datetime
import math
import os
import sys
import textwrap

from .._errors import ValvewatchError


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "serve",
        help="serve the web dashboard (fleet, valve trends, alarms) over a store",
        description=textwrap.dedent(
            """\
            Serve a web dashboard over the monitor's store: the fleet with each
            valve's NE 107 status, a valve's trends of window score and residual,
            and the ISA-18.2 alarm list with acknowledge and shelve (the same
            code as 'valvewatch alarms ack/shelve'). It reads the store while a
            monitor writes it, and pushes each change to the open pages
            (server-sent events).

            STORE may also be a fleet results directory ('valvewatch fleet detect
            --out'): its valves, verdicts and diagnoses, read-only, without alarms.

            Safe by default: it binds to 127.0.0.1 and answers only requests for
            its loopback names (and the address it is bound to): --allowed-host adds
            the names it is reached by. Bound to any other address it needs
            --users (viewers read, operators act) or --token (one operator), with
            secrets of at least 16 varied characters, or --read-only. The token
            can also come from VALVEWATCH_WEB_TOKEN. --tls-cert and --tls-key make
            it speak HTTPS. Once it listens it says its address on stderr (the
            port it chose for --port 0). Needs the valvewatch[web] extra
            (Starlette, uvicorn and Jinja2).

            The pages show times in the browser's time zone beside UTC, or in
            --timezone. Each valve's description, service, area and unit come from
            the [[valve]] tables of --config, or from --tags (a monitor
            configuration, or a fleet manifest with those columns).

            --shift-report FILE.html writes the shift report of the store (its
            alarms with their state changes and who acted, the valves by status,
            the faults found with their diagnosis, the signal problems) as one
            printable HTML file, and exits: the 8 hours up to now, or --since and
            --until."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch serve plant-store
              valvewatch serve plant-store --port 8080 --read-only
              valvewatch serve plant-store --host 0.0.0.0 --allowed-host hmi.plant.example \\
                  --users users.toml --tls-cert hmi.pem --tls-key hmi.key
              valvewatch serve plant/results
              valvewatch serve plant-store --config plant.toml --timezone Europe/Warsaw
              valvewatch serve plant-store --shift-report shift.html --since 8h"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("store", metavar="STORE", help="the monitor's store directory, or fleet results")
    p.add_argument(
        "--config",
        metavar="MONITOR.toml",
        help="the monitor's configuration: each valve's page then shows its model",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument(
        "--port", type=int, default=8050, help="TCP port (default 8050; 0: any free port)"
    )
    p.add_argument(
        "--allowed-host",
        action="append",
        default=[],
        metavar="NAME",
        help="a host name the dashboard is reached by, beside the loopback names (repeatable)",
    )
    p.add_argument(
        "--users",
        metavar="FILE.toml",
        help="[[user]] tables (name, role operator|viewer, password_hash): every page then "
        "needs a user",
    )
    p.add_argument(
        "--token", metavar="T", help="one operator's token that alarm actions must carry"
    )
    p.add_argument("--tls-cert", metavar="PEM", help="serve HTTPS with this certificate chain")
    p.add_argument("--tls-key", metavar="PEM", help="the private key of --tls-cert")
    p.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="the longest a client may take to send a request's head or an action's body,"
        " s (default 10)",
    )
    p.add_argument(
        "--read-only", action="store_true", help="show only: refuse acknowledge and shelve"
    )
    p.add_argument(
        "--tags",
        metavar="FILE",
        help="each valve's description, service, area and unit: a monitor configuration "
        "(.toml, its [[valve]] tables) or a fleet manifest (.csv with those columns)",
    )
    p.add_argument(
        "--timezone",
        metavar="ZONE",
        help="show times in this IANA time zone beside UTC (default: the browser's)",
    )
    p.add_argument(
        "--shift-report",
        metavar="FILE.html",
        help="write the store's shift report as one printable HTML file, and exit",
    )
    p.add_argument(
        "--since",
        metavar="T",
        help="the shift report's start: ISO 8601 (UTC unless it has an offset) or a time ago "
        "such as 8h (default: 8 h before --until)",
    )
    p.add_argument("--until", metavar="T", help="the shift report's end, as --since (default: now)")
    p.add_argument(
        "--force", action="store_true", help="replace the --shift-report file if it exists"
    )
    p.add_argument(
        "--poll",
        type=float,
        default=5.0,
        metavar="S",
        help="the most often a page redraws, and its refresh interval without live updates,"
        " s (default 5)",
    )
    p.set_defaults(func=run)


def _shift_report(args: argparse.Namespace) -> int:
    """``--shift-report FILE``: write the report and say where."""
    import time

    from ..fleet import is_fleet_results, is_loop_results
    from ..live import parse_time
    from ..web import time_zone, write_shift_report
    from ._common import check_output_path

    if is_fleet_results(args.store) or is_loop_results(args.store):
        raise ValvewatchError(
            f"--shift-report: {args.store} is a fleet results directory; a shift report is "
            "made from a monitor's store (fleet results have 'valvewatch fleet report')"
        )
    now = time.time()
    try:
        until = None if args.until is None else parse_time(args.until, now)
        since = None if args.since is None else parse_time(args.since, now)
    except ValvewatchError as exc:
        raise ValvewatchError(f"--since/--until: {exc}") from None
    tz = time_zone(args.timezone) if args.timezone else _local_zone()
    out = check_output_path(args.shift_report, force=args.force)
    r = write_shift_report(args.store, out, since=since, until=until, tz=tz, now=now)
    print(
        f"valvewatch serve: the shift report of {args.store} from {r['since_time'][:16]} to "
        f"{r['until_time'][:16]} UTC ({r['counts']['alarms']}) written to {out}",
        file=sys.stderr,
    )
    return 0


def _local_zone() -> datetime.tzinfo | None:
    """This machine's time zone (None where it is UTC: the report then says UTC only)."""
    tz = datetime.datetime.now().astimezone().tzinfo
    off = None if tz is None else tz.utcoffset(None)
    return None if off == datetime.timedelta(0) else tz


def run(args: argparse.Namespace) -> int:
    if args.shift_report is None and (args.since or args.until or args.force):
        raise ValvewatchError("--since, --until and --force go with --shift-report FILE.html")
    if args.shift_report is not None:
        return _shift_report(args)
    try:
        import jinja2  # noqa: F401
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as exc:
        raise ValvewatchError(
            f"serve needs the dashboard's packages ({exc}); install them with "
            "pip install 'valvewatch[web]'"
        ) from None
    from ..web import check_binding, read_tags, read_users, serve, time_zone

    if args.timezone:
        time_zone(args.timezone)  # checked before any port is opened
    token = args.token or os.environ.get("VALVEWATCH_WEB_TOKEN") or None
    users, plain = read_users(args.users) if args.users else (None, [])
    check_binding(args.host, args.port, token, args.read_only, users, plain)
    for option, value in (("--poll", args.poll), ("--timeout", args.timeout)):
        if not (math.isfinite(value) and value > 0):
            raise ValvewatchError(f"{option} must be a positive number of seconds, got {value}")
    serve(
        args.store,
        host=args.host,
        port=args.port,
        token=token,
        users=users,
        read_only=args.read_only,
        poll_s=args.poll,
        config=args.config,
        allowed_host=args.allowed_host,
        tls_cert=args.tls_cert,
        tls_key=args.tls_key,
        timeout_s=args.timeout,
        tags=read_tags(args.tags) if args.tags else None,
        timezone=args.timezone,
    )
    return 0
