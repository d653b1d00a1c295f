"""Pieces shared by the commands: one-line usage errors, data-file options, output files."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import NoReturn

from .._errors import DataError
from ..data import DEFAULT_INPUT, DEFAULT_OUTPUT, DEFAULT_TIME, Dataset, read_dataset


class UsageError(Exception):
    """A command-line option has a value the command cannot use."""


class VWArgumentParser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (and exit status 2) instead of exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message} (see '{self.prog} --help')")


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a positive whole number, got {text!r}"
        ) from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return v


def nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return v


def finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def positive_float(text: str) -> float:
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def nonneg_float(text: str) -> float:
    v = finite_float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def fraction(text: str) -> float:
    v = finite_float(text)
    if not 0 <= v < 1:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {text!r}")
    return v


def value_range(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected LO,HI (two numbers), got {text!r}")
    lo, hi = (finite_float(p.strip()) for p in parts)
    if lo == hi:
        raise argparse.ArgumentTypeError(f"LO and HI must differ, got {text!r}")
    return lo, hi


def add_data_options(p: argparse.ArgumentParser, *, output: bool = True) -> None:
    """The column-mapping options of every command that reads a record."""
    g = p.add_argument_group("data file layout (CSV or Parquet with a header)")
    g.add_argument(
        "--input-col",
        default=DEFAULT_INPUT,
        metavar="NAME",
        help=f"column of the valve input (default: {DEFAULT_INPUT})",
    )
    if output:
        g.add_argument(
            "--output-col",
            default=DEFAULT_OUTPUT,
            metavar="NAME",
            help=f"column of the stem position (default: {DEFAULT_OUTPUT})",
        )
    g.add_argument(
        "--time-col",
        default=DEFAULT_TIME,
        metavar="NAME",
        help=f"column of the time in seconds (default: {DEFAULT_TIME}); without it give --dt",
    )
    g.add_argument(
        "--input-range",
        type=value_range,
        default=(20.0, 100.0),
        metavar="LO,HI",
        help="input values that mean 0 and 100 %% of stroke demanded (default: 20,100 kPa; "
        "e.g. 4,20 for mA, 0,100 for %%; HI < LO reverses the signal)",
    )
    if output:
        g.add_argument(
            "--output-range",
            type=value_range,
            default=(0.0, 1.0),
            metavar="LO,HI",
            help="position values that mean closed and fully stroked (default: 0,1; 0,100 for %%)",
        )


def load_record(args: argparse.Namespace, path: str, *, require_output: bool = True) -> Dataset:
    """Read the record at ``path`` with the command's layout options."""
    return read_dataset(
        path,
        input_col=args.input_col,
        output_col=getattr(args, "output_col", None),
        time_col=args.time_col,
        input_range=args.input_range,
        output_range=getattr(args, "output_range", (0.0, 1.0)),
        dt=getattr(args, "dt", None),
        require_output=require_output,
    )


def check_output_path(path: str, *, force: bool, inputs: tuple[str, ...] = ()) -> Path:
    """Refuse to overwrite an existing file unless ``--force``, and never an input file."""
    p = Path(path)
    for src in inputs:
        if src and Path(src).exists() and p.exists() and p.resolve() == Path(src).resolve():
            raise DataError(f"{path}: is also an input file; choose another output name")
    if p.exists() and p.is_dir():
        raise DataError(f"{path}: is a folder; give a file name")
    if p.exists() and not force:
        raise DataError(f"{path}: already exists; choose another name or pass --force")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise DataError(f"{path}: the folder '{parent}' does not exist")
    return p


def info(args: argparse.Namespace, text: str) -> None:
    """Progress and context on stderr, unless --quiet."""
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr, flush=True)
