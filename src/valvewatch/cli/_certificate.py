"""``valvewatch certificate create``: an OPC UA application instance certificate and key."""

from __future__ import annotations

import argparse
import textwrap

from .._errors import ValvewatchError
from ._common import info

SUMMARY = "make an OPC UA application instance certificate and key (for secure OPC UA)"


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "certificate",
        help=SUMMARY,
        description=textwrap.dedent(
            """\
            Make an OPC UA application instance certificate and its private key, with
            asyncua's own helpers (RSA 2048, self-signed, SHA-256; the application URI
            urn:valvewatch:NAME and the host names as subject alternative names; for a
            client and a server). Writes DIR/NAME.der (the certificate: give it to the
            other side to trust) and DIR/NAME.pem (the key, mode 600: keep it there).
            Name them in the monitor's [source] certificate / private_key, its
            [server] certificate / private_key, or sim-plant's --certificate /
            --private-key; see 'valvewatch docs monitoring', "Security"."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch certificate create --out pki --name monitor
              valvewatch certificate create --out pki --name plant --host plant.example"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("action", choices=("create",), help="what to do")
    p.add_argument("--out", required=True, metavar="DIR", help="the folder to write to")
    p.add_argument("--name", required=True, metavar="NAME", help="the application's name")
    p.add_argument(
        "--host",
        action="append",
        default=[],
        metavar="HOST",
        help="a host name or IP address it is reached at (repeatable; default: this "
        "machine's name, localhost and 127.0.0.1)",
    )
    p.add_argument(
        "--days", type=int, default=730, metavar="N", help="valid for N days (default: 730)"
    )
    p.add_argument("--force", action="store_true", help="replace existing files of that name")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        from ..live.opcua import create_certificate
    except ImportError as exc:
        raise ValvewatchError(
            f"certificate needs the asyncua package ({exc}); install valvewatch[live]"
        ) from None
    made = create_certificate(
        args.out, args.name, hosts=args.host, days=args.days, force=args.force
    )
    print(f"certificate {made.certificate} (application URI {made.application_uri}, valid "
          f"{made.days} day{'' if made.days == 1 else 's'})")  # fmt: skip
    print(f"private key {made.private_key} (mode 600)")
    print(f"SHA-256 thumbprint {made.thumbprint}")
    info(args, "give the certificate file to the other side to trust; keep the key here")
    return 0
