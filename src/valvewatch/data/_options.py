"""How to read a record: one frozen set of options from the caller to the readers.

:class:`ReadOptions` holds every data-layout option of :func:`~valvewatch.data.read_dataset`
(columns, units, ranges, time column, sample time, file format details, gaps and
resampling, the time span to keep) with its default, checked once when it is made.
A front end builds one from its own options and passes it on whole.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, fields, replace
from typing import Any

from .._errors import ParameterError
from .._validation import is_finite_real as _number
from ._mat import CHANNELS as MAT_CHANNELS
from ._time import DUPLICATE_POLICIES, RESAMPLE_POLICIES

__all__ = [
    "DEFAULT_INPUT",
    "DEFAULT_INPUT_RANGE",
    "DEFAULT_MAX_GAP_SAMPLES",
    "DEFAULT_OUTPUT",
    "DEFAULT_OUTPUT_RANGE",
    "DEFAULT_TIME",
    "LAYOUTS",
    "ReadOptions",
    "read_options",
]

DEFAULT_TIME = "time_s"
DEFAULT_INPUT = "pressure_kpa"
DEFAULT_OUTPUT = "position"
DEFAULT_INPUT_RANGE = (20.0, 100.0)
DEFAULT_OUTPUT_RANGE = (0.0, 1.0)
#: Default longest bridged step, in sample times.
DEFAULT_MAX_GAP_SAMPLES = 3.0
LAYOUTS = ("auto", "wide", "long")

Column = str | int


@dataclass(frozen=True)
class ReadOptions:
    """The data-layout options of :func:`~valvewatch.data.read_dataset`, with their defaults.

    Parameters
    ----------
    input_col, output_col, time_col : str or int
        Columns of the valve input, the stem position and the time, by name or by
        0-based position. A name also matches ignoring case, without a bracketed unit
        (``CV`` finds ``CV [%]``) or as the last part of a tag (``PV`` finds
        ``FIC101.PV``). In a long table they are tag names. If the default
        ``time_s`` is absent, a column named ``time``, ``timestamp``, ``t`` ... is
        used; without any time column ``dt`` is needed. ``time_col=None`` ignores
        time stamps; ``output_col=None`` reads no output.
    input_range, output_range : (float, float), optional
        Engineering values that map to 0 and 1; reversed ranges (``100,0`` for a
        valve reported as % closing) are allowed. By default from the unit: kPa
        20..100, bar 0.2..1, psi 3..15, mA 4..20, % 0..100, fraction 0..1 (the input
        defaults to kPa, the output to fraction).
    input_unit, output_unit : str, optional
        The unit (``kPa``, ``bar``, ``psi``, ``mA``, ``%``, ``fraction``) when the
        header does not say it.
    dt : float, optional
        Sample time, s. By default the median step of the time stamps; if given and
        different, the record is resampled to it.
    layout : {"auto", "wide", "long"}
        ``long``: rows of (tag, time, value); ``auto`` reads a long table when the
        input column is not a column but a tag of the tag column.
    tag_col, value_col, quality_col : str or int, optional
        Columns of a long table (found by name when not given: ``tag``/``name``,
        ``value``, ``quality``/``status``). Rows whose quality is not good are missing.
    delimiter, decimal : str, optional
        Force the text delimiter (one character) or the decimal mark (``.`` or ``,``).
    mat_var : str, optional
        The MATLAB variable to read.
    mat_channels : {"auto", "rows", "columns"}
        Whether MATLAB channels are rows or columns of the matrix (auto: the shorter side).
    max_gap : float, optional
        Longest step between two valid samples, s, that is bridged when resampling
        (default: 3 sample times); longer gaps split the record into segments.
    resample : {"linear", "previous"}
        Value between two samples: linear interpolation, or the earlier sample.
    duplicates : {"last", "first", "mean", "error"}
        What to do with rows whose time stamp repeats.
    missing_values : tuple of str
        More texts to read as missing (besides empty, NaN and historian statuses).
    time_format : str, optional
        ``strftime`` format of date-time stamps when they are not ISO 8601.
    start, end : float, optional
        Keep only the samples from ``start`` to before ``end`` seconds after the first
        sample (:meth:`Dataset.between`); ``None`` leaves that side open.

    Raises
    ------
    ParameterError
        An option outside what it accepts, named as above.

    Examples
    --------
    >>> ReadOptions(input_col="CV", input_range=(0, 100)).input_range
    (0.0, 100.0)
    """

    input_col: Column = DEFAULT_INPUT
    output_col: Column | None = DEFAULT_OUTPUT
    time_col: Column | None = DEFAULT_TIME
    input_range: tuple[float, float] | None = None
    output_range: tuple[float, float] | None = None
    input_unit: str | None = None
    output_unit: str | None = None
    dt: float | None = None
    layout: str = "auto"
    tag_col: Column | None = None
    value_col: Column | None = None
    quality_col: Column | None = None
    delimiter: str | None = None
    decimal: str | None = None
    mat_var: str | None = None
    mat_channels: str = "auto"
    max_gap: float | None = None
    resample: str = "linear"
    duplicates: str = "last"
    missing_values: tuple[str, ...] = ()
    time_format: str | None = None
    start: float | None = None
    end: float | None = None

    def __post_init__(self) -> None:
        for name in ("input_range", "output_range"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _range(name, value))
        object.__setattr__(self, "missing_values", _texts(self.missing_values))
        for name, allowed in (
            ("layout", LAYOUTS),
            ("duplicates", DUPLICATE_POLICIES),
            ("resample", RESAMPLE_POLICIES),
            ("mat_channels", MAT_CHANNELS),
        ):
            value = getattr(self, name)
            _check(name, value in allowed, "one of " + ", ".join(map(repr, allowed)), value)
        for name in ("dt", "max_gap", "end"):
            value = getattr(self, name)
            _check(name, value is None or _positive(value), "a positive number of seconds", value)
        ok = self.start is None or (_number(self.start) and self.start >= 0)
        _check("start", ok, "a number of seconds >= 0", self.start)
        if self.start is not None and self.end is not None and self.end <= self.start:
            raise ParameterError(
                f"end={self.end:g} must be after start={self.start:g}", params=("end", "start")
            )
        d = self.delimiter
        ok = d is None or (isinstance(d, str) and len(d) == 1 and d not in "\r\n\"'")
        _check("delimiter", ok, "one character (',', ';', a tab)", d)
        _check("decimal", self.decimal in (None, ".", ","), "'.' or ','", self.decimal)

    def replace(self, **changes: Any) -> ReadOptions:
        """A copy with ``changes`` (names as the fields); unknown names are a TypeError."""
        return replace(self, **changes)


def read_options(options: ReadOptions | None = None, **changes: Any) -> ReadOptions:
    """``options`` (default: all defaults) with ``changes`` applied, as one ReadOptions.

    Raises
    ------
    TypeError
        A name in ``changes`` that is not a field of :class:`ReadOptions`.
    """
    base = ReadOptions() if options is None else options
    if not isinstance(base, ReadOptions):
        raise TypeError(f"options must be a ReadOptions, got {type(base).__name__}")
    unknown = sorted(set(changes) - {f.name for f in fields(ReadOptions)})
    if unknown:
        raise TypeError(f"unknown read option(s): {', '.join(unknown)}")
    return replace(base, **changes) if changes else base


def _check(name: str, ok: bool, expected: str, got: object) -> None:
    if not ok:
        raise ParameterError(
            f"The '{name}' parameter of ReadOptions must be {expected}. Got {got!r} instead.",
            params=(name,),
        )


def _positive(x: object) -> bool:
    return _number(x) and float(x) > 0  # type: ignore[arg-type]


def _range(name: str, value: object) -> tuple[float, float]:
    ok = isinstance(value, tuple | list) and len(value) == 2 and all(_number(v) for v in value)
    _check(name, ok, "two finite numbers (LO, HI)", value)
    lo, hi = (float(v) for v in value)  # type: ignore[attr-defined]
    _check(name, lo != hi, "two different numbers (LO, HI)", value)
    return lo, hi


def _texts(values: Iterable[str]) -> tuple[str, ...]:
    if isinstance(values, str):
        return (values,)
    return tuple(str(v) for v in values)
