"""Pieces shared by the commands: one-line usage errors, data-file options, output files."""

from __future__ import annotations

import argparse
import math
import os
import re
import stat
import sys
from collections.abc import Mapping
from dataclasses import fields
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any, NoReturn

from .._errors import DataError, ModelFileError, OutputError, ParameterError, output_error
from ..data import (
    DEFAULT_INPUT,
    DEFAULT_MAX_GAP_SAMPLES,
    DEFAULT_OUTPUT,
    DEFAULT_TIME,
    DUPLICATE_POLICIES,
    LAYOUTS,
    MAT_CHANNELS,
    RESAMPLE_POLICIES,
    UNIT_RANGES,
    Dataset,
    ReadOptions,
    read_dataset,
)
from ..model import MAPPED_OPTIONS, DataMapping, TrainingRecord

#: Units accepted by --input-unit and --output-unit.
UNITS = tuple(UNIT_RANGES)
#: The defaults of the data-layout options: those of the library, in one place.
READ_DEFAULTS = ReadOptions()
#: Help of --dt where a command says nothing else.
DT_HELP = (
    "sample time, s, when the file has no time column (default: the median step of the "
    "time column); a different value resamples the record"
)


class UsageError(Exception):
    """A command-line option has a value the command cannot use."""


class VWArgumentParser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (and exit status 2) instead of exiting.

    Descriptions and epilogs may write a percent sign as ``%%`` whatever the
    formatter: argparse only %-formats them when they mention ``%(prog)s``, so
    the escape is undone here for the others, and ``%%`` means ``%`` everywhere.
    """

    def format_help(self) -> str:
        for attr in ("description", "epilog"):
            text = getattr(self, attr)
            if text and "%%" in text and "%(prog)" not in text:
                setattr(self, attr, text.replace("%%", "%"))
        return super().format_help()

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: error: {message} (see '{self.prog} --help')")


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


def even_int(text: str) -> int:
    """A trial count: even, >= 2 (half normal, half faulty)."""
    v = positive_int(text)
    if v < 2 or v % 2:
        raise argparse.ArgumentTypeError(
            f"expected an even number >= 2 (half normal, half faulty), got {text!r}"
        )
    return v


def open_fraction(text: str) -> float:
    """A fraction strictly between 0 and 1."""
    v = fraction(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a fraction in (0, 1), got {text!r}")
    return v


def value_range(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected LO,HI (two numbers), got {text!r}")
    lo, hi = (finite_float(p.strip()) for p in parts)
    if lo == hi:
        raise argparse.ArgumentTypeError(f"LO and HI must differ, got {text!r}")
    return lo, hi


def delimiter_text(text: str) -> str:
    """``tab``, ``\\t``, ``comma``, ``semicolon`` or a single character."""
    named = {"tab": "\t", "\\t": "\t", "comma": ",", "semicolon": ";", "space": " ", "pipe": "|"}
    d = named.get(text.lower(), text)
    if len(d) != 1 or d in "\r\n\"'":
        raise argparse.ArgumentTypeError(
            f"expected one character, 'tab', 'comma' or 'semicolon', got {text!r}"
        )
    return d


def text_list(text: str) -> tuple[str, ...]:
    """Comma-separated texts: ``"Bad Value,Frozen"``."""
    return tuple(t.strip() for t in text.split(",") if t.strip())


#: How the data options relate to a model's stored mapping (said in every command's help).
MODEL_DEFAULTS_HELP = (
    "Commands that read a record with a MODEL (detect, predict) take every one of these "
    "options, except --start and --end, from the data mapping stored in the model by "
    "'train' (see 'valvewatch model-info MODEL'); an option given here overrides its field. "
    "The defaults below apply to train, inspect and simulate, and to a model without a mapping."
)
#: Namespace attribute holding the data-layout options given on the command line.
GIVEN = "given_data_options"


class GivenStore(argparse._StoreAction):
    """``store``, and remember that the option was given (to override a model's mapping)."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: object,
        option_string: str | None = None,
    ) -> None:
        setattr(namespace, self.dest, values)
        given = set(getattr(namespace, GIVEN, ()))
        given.add(self.dest)
        setattr(namespace, GIVEN, given)


def add_data_options(
    p: argparse.ArgumentParser, *, output: bool = True, dt_help: str = DT_HELP
) -> None:
    """The options that say how to read a record, shared by every command that reads one.

    Layout (columns, units, ranges), the sample time, file format details (delimiter,
    MATLAB variable) and time handling (gaps, resampling, duplicates, the span kept).
    Their destinations are the fields of :class:`~valvewatch.data.ReadOptions`, which
    :func:`read_options` builds from them; their defaults are its defaults.
    """
    g = p.add_argument_group(
        "data file layout (CSV/TSV, Parquet or MATLAB; columns by name or 0-based position)",
        MODEL_DEFAULTS_HELP,
    )
    g.add_argument(
        "--input-col",
        action=GivenStore,
        default=DEFAULT_INPUT,
        metavar="NAME",
        help=f"column (or tag, in a long table) of the valve input (default: {DEFAULT_INPUT})",
    )
    if output:
        g.add_argument(
            "--output-col",
            action=GivenStore,
            default=DEFAULT_OUTPUT,
            metavar="NAME",
            help=f"column (or tag) of the stem position (default: {DEFAULT_OUTPUT})",
        )
    g.add_argument(
        "--time-col",
        action=GivenStore,
        default=DEFAULT_TIME,
        metavar="NAME",
        help=f"column of the time: seconds or ISO 8601 date-times (default: {DEFAULT_TIME}, "
        "else a column named time, timestamp, t, ...); without one give --dt",
    )
    g.add_argument(
        "--dt", action=GivenStore, type=positive_float, default=None, metavar="S", help=dt_help
    )
    g.add_argument(
        "--input-range",
        action=GivenStore,
        type=value_range,
        default=None,
        metavar="LO,HI",
        help="input values that mean 0 and 100 %% of stroke demanded (default: from the unit: "
        "20,100 kPa, 4,20 mA, 0,100 %%, 3,15 psi; HI < LO reverses the signal)",
    )
    g.add_argument(
        "--input-unit",
        action=GivenStore,
        choices=UNITS,
        default=None,
        help="unit of the input when the header does not say it (e.g. 'CV [%%]' says %%; "
        "default: kPa)",
    )
    if output:
        g.add_argument(
            "--output-range",
            action=GivenStore,
            type=value_range,
            default=None,
            metavar="LO,HI",
            help="position values that mean closed and fully stroked (default: from the unit: "
            "0,1 fraction, 0,100 %%; 100,0 for a valve reported as %% closing)",
        )
        g.add_argument(
            "--output-unit",
            action=GivenStore,
            choices=UNITS,
            default=None,
            help="unit of the position when the header does not say it (default: fraction)",
        )
    f = p.add_argument_group("data file format")
    f.add_argument(
        "--layout",
        action=GivenStore,
        choices=LAYOUTS,
        default=READ_DEFAULTS.layout,
        help="wide: a column per signal; long: rows of tag, time, value (default: auto)",
    )
    f.add_argument(
        "--tag-col", action=GivenStore, default=None, metavar="NAME", help="long layout: tag column"
    )
    f.add_argument(
        "--value-col",
        action=GivenStore,
        default=None,
        metavar="NAME",
        help="long layout: value column",
    )
    f.add_argument(
        "--quality-col",
        action=GivenStore,
        default=None,
        metavar="NAME",
        help="long layout: quality column; rows that are not Good are missing",
    )
    f.add_argument(
        "--delimiter",
        action=GivenStore,
        type=delimiter_text,
        default=None,
        metavar="C",
        help="field delimiter of a text file (default: comma, semicolon or tab, detected)",
    )
    f.add_argument(
        "--decimal",
        action=GivenStore,
        choices=(".", ","),
        default=None,
        help="decimal mark of a text file (default: detected)",
    )
    f.add_argument(
        "--mat-var",
        action=GivenStore,
        default=None,
        metavar="NAME",
        help="MATLAB file: the variable to read",
    )
    f.add_argument(
        "--mat-channels",
        action=GivenStore,
        choices=MAT_CHANNELS,
        default=READ_DEFAULTS.mat_channels,
        help="MATLAB file: channels are the rows or the columns of the matrix (default: auto, "
        "the shorter side)",
    )
    t = p.add_argument_group("time stamps, gaps and missing values")
    t.add_argument(
        "--max-gap",
        action=GivenStore,
        type=positive_float,
        default=None,
        metavar="S",
        help="longest step between valid samples that is bridged, s; longer gaps split the "
        f"record into segments (default: {DEFAULT_MAX_GAP_SAMPLES:g} sample times)",
    )
    t.add_argument(
        "--resample",
        action=GivenStore,
        choices=RESAMPLE_POLICIES,
        default=READ_DEFAULTS.resample,
        help="value between samples when the stamps are irregular: linear interpolation or "
        "the previous sample (default: linear)",
    )
    t.add_argument(
        "--duplicates",
        action=GivenStore,
        choices=DUPLICATE_POLICIES,
        default=READ_DEFAULTS.duplicates,
        help="rows with a repeated time stamp: keep the last, the first, their mean, or "
        "refuse (default: last)",
    )
    t.add_argument(
        "--missing-values",
        action=GivenStore,
        type=text_list,
        default=READ_DEFAULTS.missing_values,
        metavar="TEXT,...",
        help="more cell texts that mean no value (empty cells, NaN and historian statuses "
        "such as Bad, I/O Timeout, Shutdown are already)",
    )
    t.add_argument(
        "--start",
        action=GivenStore,
        type=nonneg_float,
        default=None,
        metavar="S",
        help="use only the samples from S seconds after the first one (default: from the start)",
    )
    t.add_argument(
        "--end",
        action=GivenStore,
        type=positive_float,
        default=None,
        metavar="S",
        help="use only the samples before S seconds after the first one (default: to the end); "
        "e.g. --end 1800 for the first half hour, --start 1800 for the rest",
    )
    t.add_argument(
        "--time-format",
        action=GivenStore,
        default=None,
        metavar="FMT",
        help="strftime format of date-times that are not ISO 8601 (e.g. '%%d.%%m.%%Y %%H:%%M:%%S')",
    )


def read_options(
    args: argparse.Namespace, stored: Mapping[str, Any] | None = None, *, model: str = "MODEL"
) -> ReadOptions:
    """The :class:`~valvewatch.data.ReadOptions` of the command's data options.

    A command without ``--output-col`` (``simulate --input``) reads no output column.
    With ``stored`` (the read options of a model's data mapping) those are the
    defaults and only the options given on the command line override them, field by
    field; ``--start`` and ``--end`` always come from the command line. A unit given
    without its range drops the stored range of that signal (the unit's range applies).

    Raises
    ------
    ModelFileError
        If the stored options, with the given ones, do not make a ReadOptions
        (naming the model file ``model`` and the field).
    """
    given = {f.name: getattr(args, f.name) for f in fields(ReadOptions) if hasattr(args, f.name)}
    given.setdefault("output_col", None)
    if stored is None:
        return ReadOptions(**given)
    explicit = set(getattr(args, GIVEN, ())) & set(given)
    # a field the mapping does not hold (one it never stored) keeps the command's value
    merged = {**given, **stored, **{k: given[k] for k in explicit}}
    for sig in ("input", "output"):
        if f"{sig}_unit" in explicit and f"{sig}_range" not in explicit:
            merged[f"{sig}_range"] = None
    merged["start"], merged["end"] = given.get("start"), given.get("end")
    try:
        return ReadOptions(**merged)
    except ParameterError as exc:
        if set(exc.params) & explicit:
            raise
        name = exc.params[0] if exc.params else "?"
        raise ModelFileError(f"{model}: field 'data.read_options.{name}': {exc}") from None


def _shown(v: Any) -> str:
    if isinstance(v, tuple | list):
        return ",".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v)
    return "(none)" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


def mapped_options(args: argparse.Namespace, model: Any, model_path: str) -> ReadOptions:
    """The ReadOptions for a record read with ``model``: its data mapping, flags overriding.

    Says once on stderr which given options differ from the model's mapping. A
    model without a mapping (an older file, or one fitted from arrays) gives the
    command's options as they are.
    """
    mapping = getattr(model, "data_mapping_", None)
    if mapping is None:
        return read_options(args)
    stored = dict(mapping.read_options)
    opts = read_options(args, stored, model=model_path)
    changed = [
        f"{flag_of(k)} {_shown(getattr(opts, k))} (model: {_shown(stored[k])})"
        for k in sorted(set(getattr(args, GIVEN, ())) & set(stored))
        if _shown(getattr(opts, k)) != _shown(stored[k])
    ]
    if changed:
        info(args, f"note: overriding the data mapping of {model_path}: " + "; ".join(changed))
    return opts


def mapping_of(
    ds: Dataset,
    opts: ReadOptions,
    file: str,
    validation: Dataset | None = None,
    validation_file: str | None = None,
) -> DataMapping:
    """The data mapping to store in a model trained on ``ds`` read with ``opts``.

    The ranges and the sample time are those in effect for ``ds`` (given, or found
    from the units and the time stamps), so that a record read with the mapping is
    normalised and sampled as the training record was.
    """
    stored: dict[str, Any] = {k: getattr(opts, k) for k in MAPPED_OPTIONS}
    stored["input_range"] = (float(ds.input_map.low), float(ds.input_map.high))
    stored["output_range"] = (float(ds.output_map.low), float(ds.output_map.high))
    stored["dt"] = float(ds.dt)
    return DataMapping(
        read_options=stored,
        input_name=str(ds.input_name),
        output_name=str(ds.output_name),
        input_unit=str(ds.input_map.unit),
        output_unit=str(ds.output_map.unit),
        train=_record(ds, file),
        validation=None if validation is None else _record(validation, validation_file),
    )


def _record(ds: Dataset, file: str | None) -> TrainingRecord:
    t = ds.time_s
    start = 0.0 if t is None else float(t[0])
    end = start + ds.n_samples * ds.dt if t is None else float(t[-1]) + float(ds.dt)
    t0 = getattr(ds.report, "time_start", None) if ds.report is not None else None
    start_time = end_time = None
    if isinstance(t0, str):
        try:
            origin = datetime.fromisoformat(t0)
            start_time = (origin + timedelta(seconds=start)).isoformat()
            end_time = (origin + timedelta(seconds=end)).isoformat()
        except ValueError:
            pass
    return TrainingRecord(
        file=None if file is None else str(file),
        samples=int(ds.n_samples),
        start_s=start,
        end_s=end,
        start_time=start_time,
        end_time=end_time,
    )


def load_record(
    args: argparse.Namespace,
    path: str,
    *,
    require_output: bool = True,
    model: Any = None,
    model_path: str = "MODEL",
) -> Dataset:
    """Read the record at ``path`` with the command's data options (see ``add_data_options``).

    With ``model``, the model's data mapping gives the defaults (:func:`mapped_options`).
    """
    opts = read_options(args) if model is None else mapped_options(args, model, model_path)
    return read_dataset(path, opts, require_output=require_output)


#: Python parameters whose command-line option is not the name with dashes.
FLAG_NAMES = {
    "n_sigmoids": "--sigmoids",
    "n_starts": "--starts",
    "n_average": "--average",
    "sigmoid_grid": "--sigmoid-grid",
    "rng": "--seed",
}
#: Parameter names that cannot be mistaken for words: mapped wherever a message has them.
_FIELDS = tuple(f.name for f in fields(ReadOptions))
_DISTINCT = tuple(n for n in _FIELDS if "_" in n)


def flag_of(name: str) -> str:
    """The command-line option of the Python parameter ``name``."""
    return FLAG_NAMES.get(name, "--" + name.replace("_", "-"))


def flag_message(exc: BaseException) -> str:
    """The library's message with each Python parameter it names said as its option.

    The parameters are those the error lists in ``params``, the data-layout names
    (``input_range``, ``time_col`` ...) wherever they stand unquoted, and any
    data-layout name written as ``name=``: ``The 'dt'
    parameter of ReadOptions`` becomes ``--dt``, ``input_range=(LO, HI)`` becomes
    ``--input-range LO,HI``, ``dt=0.5`` becomes ``--dt 0.5``. Quoted text (a column
    name) is left alone.
    """
    text = str(exc)
    names = set(getattr(exc, "params", ())) | {n for n in _DISTINCT if n in text}
    names |= {n for n in _FIELDS if f"{n}=" in text}
    for name in sorted(names, key=len, reverse=True):
        flag, n = flag_of(name), re.escape(name)
        text = re.sub(rf"The '{n}' parameter of \w+", flag, text)
        text = re.sub(rf"(?<![\w'-]){n}=\(LO, HI\)", f"{flag} LO,HI", text)
        text = re.sub(rf"(?<![\w'-]){n}=(?=[^\s=])", f"{flag} ", text)
        text = re.sub(rf"(?<![\w'-]){n}(?![\w'=-])", flag, text)
    return text


def check_output_path(path: str, *, force: bool, inputs: tuple[str, ...] = ()) -> Path:
    """Refuse to overwrite an existing file unless ``--force``, and never an input file.

    A target that is not a regular file (a device node, a FIFO, a socket) is
    refused even with ``--force``: publishing the output would replace it.
    """
    p = Path(path)
    try:
        st: os.stat_result | None = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:  # a name too long, a loop of links, ...
        raise output_error(path, exc) from None
    if st is not None:
        for src in inputs:
            if src and _same_file(src, p):
                raise DataError(f"{path}: is also an input file; choose another output name")
        if stat.S_ISDIR(st.st_mode):
            raise DataError(f"{path}: is a folder; give a file name")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(
                f"{path}: is not a regular file (a device, FIFO or socket); writing would "
                "replace it: give the name of a file"
            )
        if not force:
            raise DataError(f"{path}: already exists; choose another name or pass --force")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise DataError(f"{path}: the folder '{parent}' does not exist")
    return p


def _same_file(a: str, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def info(args: argparse.Namespace, text: str) -> None:
    """Progress and context on stderr, unless --quiet."""
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr, flush=True)
