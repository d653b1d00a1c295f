"""The ``valvewatch`` command line: parse, call the library, print.

Every command lives in its own module with ``add_parser(subparsers)`` and
``run(args) -> int``. Errors caused by the user (bad file, bad option) print
one line on stderr and give exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
from collections.abc import Iterator, Sequence

from .. import __version__
from .._errors import ValvewatchError
from . import (
    _alarms,
    _benchmark,
    _demo,
    _detect,
    _fleet,
    _history,
    _inspect,
    _model_info,
    _monitor,
    _predict,
    _reproduce,
    _serve,
    _simplant,
    _simulate,
    _train,
)
from ._common import UsageError, VWArgumentParser, flag_message

__all__ = ["main"]

_COMMANDS = [_simulate, _inspect, _model_info, _train, _predict, _detect, _reproduce, _demo]
_COMMANDS += [_benchmark, _fleet, _alarms, _history, _simplant, _monitor, _serve]


def build_parser() -> argparse.ArgumentParser:
    parser = VWArgumentParser(
        prog="valvewatch",
        description=(
            "Find faults in pneumatic control-valve actuators from the valve input "
            "(controller output or actuator pressure) and the stem position: a neural "
            "predictor learns the healthy valve, runs beside the real one, and the energies "
            "of input, output and residual over short windows say normal or faulty."
        ),
        epilog="Run 'valvewatch COMMAND --help' for the options of one command.",
    )
    parser.add_argument("--version", action="version", version=f"valvewatch {__version__}")
    parser.add_argument(
        "-q", "--quiet", action="store_true", help="print only results and errors, no progress"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=VWArgumentParser)
    sub.required = True
    for module in _COMMANDS:
        module.add_parser(sub)
    for command in sub.choices.values():
        _accept_quiet(command)
    return parser


def _accept_quiet(parser: argparse.ArgumentParser) -> None:
    """Let ``-q`` also follow the command name (``valvewatch demo -q``), at every level."""
    if not any("--quiet" in a.option_strings for a in parser._actions):
        parser.add_argument(
            "-q",
            "--quiet",
            action="store_true",
            default=argparse.SUPPRESS,
            help="print only results and errors, no progress",
        )
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                _accept_quiet(child)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 finding, 2 bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:  # the message starts with the command, e.g. "valvewatch demo: error:"
        print(exc, file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.WARNING if args.quiet else logging.INFO,
        format="%(message)s",
        stream=sys.stderr,
    )
    with _sigterm_as_interrupt():
        try:
            return int(args.func(args))
        except (ValvewatchError, UsageError) as exc:
            print(f"valvewatch {args.command}: error: {flag_message(exc)}", file=sys.stderr)
            return 2
        except Terminated:
            print("valvewatch: terminated", file=sys.stderr)
            return 128 + signal.SIGTERM
        except KeyboardInterrupt:
            print("valvewatch: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            return 0
        except OSError as exc:  # an operating-system error no writer turned into one line
            where = f"{exc.filename}: " if exc.filename else ""
            print(
                f"valvewatch {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr
            )
            return 2


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that it unwinds as for Ctrl-C."""


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """While a command runs, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt).

    Every writer already removes its temporary file on KeyboardInterrupt, so a
    terminated command leaves the old outputs and no temporary behind, as Ctrl-C does.
    Only the main thread can take signals; elsewhere nothing changes.
    """

    def handler(signum: int, frame: object) -> None:
        raise Terminated()

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def run() -> None:  # pragma: no cover - console entry point
    sys.exit(main())
