"""``valvewatch user``: the hashed form of a password, or a new access token.

The monitor's ``[[server.user]]`` tables and the dashboard's users keep a secret only
as its salted hash (:mod:`valvewatch._users`); this command makes that hash, so that
no password needs to stand in a configuration file in plain text.
"""

from __future__ import annotations

import argparse
import getpass
import secrets
import sys
import textwrap

from .._errors import ParameterError
from .._users import check_secret_strength, hash_secret

SUMMARY = "hash a user's password for a configuration, or make a new access token"


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "user",
        help=SUMMARY,
        description=textwrap.dedent(
            """\
            Users of the monitor's OPC UA server and of the dashboard are named in
            the configuration with a role (operator: may acknowledge and shelve;
            viewer: reads only) and the hash of their secret, never the secret
            itself:

              [[server.user]]
              name = "ana"
              role = "operator"
              password_hash = "scrypt$14$8$1$..."

            'user hash' reads the secret from the terminal (asked twice) or, when
            standard input is not a terminal, its first line, and prints the hash.
            'user token' draws a new random access token, prints it on the first
            line and its hash on the second: give the token to the user, put the
            hash in the configuration."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch user hash
              printf '%s\\n' "$SECRET" | valvewatch user hash
              valvewatch user token"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("action", choices=("hash", "token"), help="what to make")
    p.set_defaults(func=run)


def _read_secret() -> str:
    if sys.stdin.isatty():
        first = getpass.getpass("secret: ")
        if getpass.getpass("again: ") != first:
            raise ParameterError("the two secrets differ; nothing was hashed")
        return first
    line = sys.stdin.readline(4097)
    if len(line) > 4096:
        raise ParameterError("standard input: the secret is longer than 4096 characters")
    return line.rstrip("\r\n")


def run(args: argparse.Namespace) -> int:
    if args.action == "token":
        token = secrets.token_urlsafe(24)
        print(token)
        print(hash_secret(token))
        return 0
    secret = _read_secret()
    check_secret_strength(secret, "the secret")
    print(hash_secret(secret))
    return 0
