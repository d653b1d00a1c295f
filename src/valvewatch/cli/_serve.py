"""``valvewatch serve``: the web dashboard over a monitor's store (needs valvewatch[web])."""

from __future__ import annotations

import argparse
import os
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

            Safe by default: it binds to 127.0.0.1; bound to any other address it
            needs --token (asked for by every acknowledge and shelve) or
            --read-only. The token can also come from VALVEWATCH_WEB_TOKEN.
            Needs the valvewatch[web] extra (Starlette and uvicorn)."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch serve plant-store
              valvewatch serve plant-store --port 8080 --read-only
              valvewatch serve plant-store --host 0.0.0.0 --token "$(cat token.txt)"
              valvewatch serve plant/results"""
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
    p.add_argument("--port", type=int, default=8050, help="TCP port (default 8050)")
    p.add_argument("--token", metavar="T", help="token that alarm actions must carry")
    p.add_argument(
        "--read-only", action="store_true", help="show only: refuse acknowledge and shelve"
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


def run(args: argparse.Namespace) -> int:
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as exc:
        raise ValvewatchError(
            f"serve needs the dashboard's packages ({exc}); install them with "
            "pip install 'valvewatch[web]'"
        ) from None
    from ..web import check_binding, serve

    token = args.token or os.environ.get("VALVEWATCH_WEB_TOKEN") or None
    check_binding(args.host, args.port, token, args.read_only)
    if not args.poll > 0:
        raise ValvewatchError(f"--poll must be a positive number of seconds, got {args.poll}")
    serve(
        args.store,
        host=args.host,
        port=args.port,
        token=token,
        read_only=args.read_only,
        poll_s=args.poll,
        config=args.config,
    )
    return 0
