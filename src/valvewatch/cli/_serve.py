"""``valvewatch serve``: the web dashboard over a monitor's store (needs valvewatch[web])."""

from __future__ import annotations

import argparse
import math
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

            Safe by default: it binds to 127.0.0.1 and answers only requests for
            its loopback names (and the address it is bound to): --allowed-host adds
            the names it is reached by. Bound to any other address it needs
            --users (viewers read, operators act) or --token (one operator), with
            secrets of at least 16 varied characters, or --read-only. The token
            can also come from VALVEWATCH_WEB_TOKEN. --tls-cert and --tls-key make
            it speak HTTPS. Once it listens it says its address on stderr (the
            port it chose for --port 0). Needs the valvewatch[web] extra
            (Starlette, uvicorn and Jinja2)."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch serve plant-store
              valvewatch serve plant-store --port 8080 --read-only
              valvewatch serve plant-store --host 0.0.0.0 --allowed-host hmi.plant.example \\
                  --users users.toml --tls-cert hmi.pem --tls-key hmi.key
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
        import jinja2  # noqa: F401
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as exc:
        raise ValvewatchError(
            f"serve needs the dashboard's packages ({exc}); install them with "
            "pip install 'valvewatch[web]'"
        ) from None
    from ..web import check_binding, read_users, serve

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
    )
    return 0
