"""The data-file options every command that reads a record shares, and the
:class:`~valvewatch.data.ReadOptions` they make (a model's stored mapping giving the defaults)."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from dataclasses import fields
from typing import Any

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
from ..pipeline import mapped_read_options
from ._args import delimiter_text, nonneg_float, positive_float, text_list, value_range
from ._flags import flag_of
from ._output import info

#: Units accepted by --input-unit and --output-unit.
UNITS = tuple(UNIT_RANGES)


#: The defaults of the data-layout options: those of the library, in one place.
READ_DEFAULTS = ReadOptions()


#: Help of --dt where a command says nothing else.
DT_HELP = (
    "sample time, s, when the file has no time column (default: the median step of the "
    "time column); a different value resamples the record"
)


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
    changes = {k: given[k] for k in explicit}
    changes["start"], changes["end"] = given.get("start"), given.get("end")
    return mapped_read_options(stored, changes, base=given, model_name=model)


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
    mapping = model.data_mapping  # a ValveModel's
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
