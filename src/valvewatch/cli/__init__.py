"""The ``valvewatch`` command line: parse, call the library, print.

Every command lives in its own module with ``add_parser(subparsers)`` and
``run(args) -> int``. Errors caused by the user (bad file, bad option) print
one line on stderr and give exit status 2, never a traceback.

The commands are listed in :data:`COMMANDS`: a name, the module of this package
that defines it, and the line ``valvewatch --help`` shows for it. A command's
module is imported only when that command is run (or its ``--help`` asked for),
so that a command pays only for the libraries it uses. To add a command:

1. write ``cli/_mycommand.py`` with ``add_parser(sub)``, which calls
   ``sub.add_parser("mycommand", help=SUMMARY, ...)`` and ``set_defaults(func=run)``,
   and ``run(args) -> int``; import heavy libraries in ``run`` or in the library
   functions it calls, not at the top of the module;
2. add ``Command("mycommand", "_mycommand", SUMMARY)`` to :data:`COMMANDS`, with
   the same ``SUMMARY`` (a test checks that they agree).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import signal
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .._errors import ValvewatchError
from ._args import UsageError, VWArgumentParser

__all__ = ["BLAS_THREADS", "COMMANDS", "Command", "build_parser", "main", "one_blas_thread"]


@dataclass(frozen=True)
class Command:
    """One command of the command line.

    Parameters
    ----------
    name : str
        What the user types: ``valvewatch NAME ...``.
    module : str
        The module of this package that defines it (``"_detect"``), with
        ``add_parser(subparsers)`` and the command's ``run`` function.
    summary : str
        Its line in ``valvewatch --help``; the ``help`` its module gives it.
    """

    name: str
    module: str
    summary: str


#: The commands, in the order ``valvewatch --help`` lists them.
COMMANDS: tuple[Command, ...] = (
    Command("simulate", "_simulate", "simulate the paper's pneumatic valve and write a data file"),
    Command("inspect", "_inspect",
            "read a data file and show what valvewatch sees (samples, dt, ranges, gaps)"),
    Command("model-info", "_model_info",
            "show what a model file holds: data mapping, training record, network, detector"),
    Command("train", "_train", "learn a healthy valve from a record and write a model file"),
    Command("predict", "_predict", "predict what the healthy valve would do for a record's input"),
    Command("detect", "_detect",
            "run a trained model beside a valve record and call each window normal or faulty"),
    Command("reproduce", "_reproduce",
            "reproduce the paper's Table 1, Fig. 3 and Fig. 5, the small-fault study and "
            "the diagnosis trials"),
    Command("demo", "_demo", "the whole job on a simulated valve: train, detect, Table 1, figures"),
    Command("benchmark", "_benchmark",
            "run valvewatch's detector on a fault-detection benchmark (DAMADICS)"),
    Command("fleet", "_fleet",
            "train and check many valves at once from a manifest (local cores or Dask)"),
    Command("alarms", "_alarms", "list a store's alarms, or acknowledge / shelve one"),
    Command("history", "_history", "print the window verdicts kept in a monitor's store"),
    Command("sim-plant", "_simplant",
            "serve simulated valves over OPC UA (a plant to point the monitor at)"),
    Command("monitor", "_monitor",
            "watch valves over OPC UA: window verdicts, ISA-18.2 alarms, NE 107 status"),
    Command("serve", "_serve",
            "serve the web dashboard (fleet, valve trends, alarms) over a store"),
    Command("loop-check", "_loop_check",
            "check control loops from OP and PV: oscillation, valve stiction and its size, travel"),
    Command("user", "_user",
            "hash a user's password for a configuration, or make a new access token"),
    Command("certificate", "_certificate",
            "make an OPC UA application instance certificate and key (for secure OPC UA)"),
    Command("docs", "_docs",
            "list the documentation installed with valvewatch, or print one page"),
)  # fmt: skip


if TYPE_CHECKING:
    _SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]
else:
    _SubParsers = argparse._SubParsersAction


class _Commands(_SubParsers):
    """The subcommands, each defined by its module when it is first needed.

    :meth:`add_command` lists a command with its summary only; :meth:`load`
    imports its module and lets it define the full parser, which happens when
    argparse dispatches to that command (or for all of them in
    ``build_parser(lazy=False)``).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._pending: dict[str, Command] = {}

    def add_command(self, command: Command) -> None:
        super().add_parser(command.name, help=command.summary)
        self._pending[command.name] = command

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        if name not in self._pending:
            return super().add_parser(name, **kwargs)
        # A listed command's module defines its parser: it replaces the placeholder, and
        # the listing keeps its place and the summary given in COMMANDS.
        del self._name_parser_map[name]
        kwargs.pop("help", None)
        parser = super().add_parser(name, **kwargs)
        del self._pending[name]
        return parser

    def load(self, name: str) -> argparse.ArgumentParser:
        """The full parser of command ``name``, importing its module if not done yet."""
        command = self._pending.get(name)
        if command is not None:
            module = importlib.import_module(f"{__name__}.{command.module}")
            module.add_parser(self)
            if name in self._pending:
                raise RuntimeError(f"{command.module} does not define the command {name!r}")
            _accept_quiet(self._name_parser_map[name])
        return self._name_parser_map[name]

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        if values and values[0] in self._pending:
            self.load(values[0])
        super().__call__(parser, namespace, values, option_string)


def build_parser(*, lazy: bool = False) -> argparse.ArgumentParser:
    """The parser of the command line.

    Parameters
    ----------
    lazy : bool
        If True, a command's module is imported (and its options defined) only when
        the command is parsed; ``valvewatch --help`` then imports none of them. By
        default every command is defined, for code that inspects the options.
    """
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
    parser.add_argument("--version", action=_Version, help="show program's version number and exit")
    parser.add_argument(
        "-q", "--quiet", action="store_true", help="print only results and errors, no progress"
    )
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="print the details of every step's progress"
    )
    parser.register("action", "commands", _Commands)
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=VWArgumentParser, action="commands"
    )
    sub.required = True
    assert isinstance(sub, _Commands)
    for command in COMMANDS:
        sub.add_command(command)
    if not lazy:
        for command in COMMANDS:
            sub.load(command.name)
    return parser


class _Version(argparse.Action):
    """``--version``: the package's version, looked up only when asked for."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any, **kwargs: Any) -> None:
        from .. import __version__

        parser._print_message(f"valvewatch {__version__}\n", sys.stdout)
        parser.exit()


def _accept_quiet(parser: argparse.ArgumentParser) -> None:
    """Let ``-q`` and ``-v`` also follow the command name (``valvewatch demo -q``), at
    every level."""
    if not any("--quiet" in a.option_strings for a in parser._actions):
        parser.add_argument(
            "-q",
            "--quiet",
            action="store_true",
            default=argparse.SUPPRESS,
            help="print only results and errors, no progress",
        )
    if not any("--verbose" in a.option_strings for a in parser._actions):
        parser.add_argument(
            "-v",
            "--verbose",
            action="store_true",
            default=argparse.SUPPRESS,
            help="print the details of every step's progress",
        )
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                _accept_quiet(child)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 finding, 2 bad input).

    Without ``argv`` (the ``valvewatch`` program) it reads ``sys.argv`` and sets BLAS
    to one thread (:func:`one_blas_thread`); with ``argv`` (a call from Python) it
    leaves the environment alone.
    """
    if argv is None:
        one_blas_thread()
    parser = build_parser(lazy=True)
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
            from ._flags import command_flags, flag_message

            text = flag_message(exc, command_flags(parser, args))
            print(f"valvewatch {args.command}: error: {text}", file=sys.stderr)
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


#: The environment variables that set how many threads BLAS uses (OpenBLAS, MKL).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread(environ: Any = None) -> None:
    """BLAS on one thread in this process and those it starts, unless the user set it.

    The command line's linear algebra is small (a valve's network, a window's noise
    model): several BLAS threads only busy-wait for one another, which costs CPU time
    and, on a loaded machine, wall-clock time as well. ``valvewatch detect`` on a
    10 000-sample record took 0.54 CPU-s with OpenBLAS's default threads and 0.38 with
    one (medians of 11 runs, load average 7.6), and ``train`` on the README's record
    26.1 against 19.8, writing the same model file. :func:`main` calls it when it runs
    as the program (no ``argv``), before numpy is imported; a variable the user set is
    kept.
    """
    env = os.environ if environ is None else environ
    for name in BLAS_THREADS:
        env.setdefault(name, "1")


def run() -> None:  # pragma: no cover - console entry point
    sys.exit(main())
