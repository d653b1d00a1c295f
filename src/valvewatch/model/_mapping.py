"""The data mapping a model was trained with: how its valve's signals are read.

A model predicts in the normalised units it was trained in (input 0..1 of its
range, position 0..1 of stroke) at the sample time it was trained at. The
mapping from a data file to those units (columns, units, ranges, the time
column, the sample time, resampling and the format details of the file) is
therefore part of the model: :class:`DataMapping` holds it, the model file
stores it as its ``data`` section, and the command line reads new records of
the same valve with it unless an option says otherwise.

The model package does not import the data layer: the read options are kept
as a plain mapping of the names of :class:`valvewatch.data.ReadOptions`
(every field except the time span ``start`` and ``end``), each checked here
for its type and range; a front end builds its ``ReadOptions`` from them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from .._errors import ModelFileError, ParameterError
from .._validation import is_finite_real as _number

__all__ = ["MAPPED_OPTIONS", "DataMapping", "ExtraInput", "TrainingRecord"]


def _column(v: Any) -> bool:
    return (isinstance(v, str) and 0 < len(v) <= 1000) or (
        isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 1_000_000
    )


def _opt(check: Callable[[Any], bool]) -> Callable[[Any], bool]:
    return lambda v: v is None or check(v)


def _positive(v: Any) -> bool:
    return _number(v) and 1e-9 <= float(v) <= 1e9


def _count(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _range(v: Any) -> bool:
    return (
        isinstance(v, list | tuple)
        and len(v) == 2
        and all(_number(x) and abs(float(x)) <= 1e12 for x in v)
        and float(v[0]) != float(v[1])
    )


def _text(limit: int) -> Callable[[Any], bool]:
    return lambda v: isinstance(v, str) and len(v) <= limit


def _choice(*allowed: str) -> Callable[[Any], bool]:
    return lambda v: v in allowed


def _texts(v: Any) -> bool:
    return isinstance(v, list | tuple) and len(v) <= 1000 and all(_text(200)(x) for x in v)


#: The read options a model stores, each with its check and what the check wants.
#: The names are those of :class:`valvewatch.data.ReadOptions` less ``start`` and
#: ``end``; the choices are checked again, and fully, when the front end builds its
#: ``ReadOptions`` from them.
MAPPED_OPTIONS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "input_col": (_column, "a column name or a 0-based position"),
    "output_col": (_opt(_column), "a column name, a 0-based position or null"),
    "time_col": (_opt(_column), "a column name, a 0-based position or null"),
    "input_range": (_range, "two different finite numbers [LO, HI]"),
    "output_range": (_opt(_range), "two different finite numbers [LO, HI] or null"),
    "input_unit": (_opt(_text(20)), "a unit name or null"),
    "output_unit": (_opt(_text(20)), "a unit name or null"),
    "dt": (_positive, "a sample time in seconds, 1e-9..1e9"),
    "layout": (_text(20), "a layout name"),
    "tag_col": (_opt(_column), "a column name, a 0-based position or null"),
    "value_col": (_opt(_column), "a column name, a 0-based position or null"),
    "quality_col": (_opt(_column), "a column name, a 0-based position or null"),
    "delimiter": (_opt(lambda v: isinstance(v, str) and len(v) == 1), "one character or null"),
    "decimal": (_choice(".", ",", None), "'.', ',' or null"),  # type: ignore[arg-type]
    "mat_var": (_opt(_text(200)), "a MATLAB variable name or null"),
    "mat_channels": (_text(20), "'auto', 'rows' or 'columns'"),
    "max_gap": (_opt(_positive), "a time in seconds, 1e-9..1e9, or null"),
    "resample": (_text(20), "a resampling policy"),
    "duplicates": (_text(20), "a duplicate policy"),
    "missing_values": (_texts, "a list of texts"),
    "time_format": (_opt(_text(200)), "a strftime format or null"),
}


@dataclass(frozen=True)
class TrainingRecord:
    """One record a model was trained or validated on.

    Attributes
    ----------
    file : str or None
        The file it was read from.
    samples : int
        Samples used.
    start_s, end_s : float
        Time of its first sample and just after its last, s (the record's own clock).
    start_time, end_time : str or None
        The same as ISO 8601 date-times, when the file had them.
    """

    file: str | None
    samples: int
    start_s: float
    end_s: float
    start_time: str | None = None
    end_time: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "samples": self.samples,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "start_time": self.start_time,
            "end_time": self.end_time,
        }


@dataclass(frozen=True)
class ExtraInput:
    """An extra measured input of a multi-input model, as read from its file.

    Attributes
    ----------
    column : str or int
        The column asked for (``--extra-input-col``), by name or 0-based position.
    name : str
        The column found in the training file.
    unit : str
        Its unit, from the column name (``P74_00_P1_kPa``: ``kPa``), or empty.
    range : (float, float)
        Engineering values that map to 0 and 1 (the normalised signal the model takes).
    range_given : bool
        True when the range was given (``--extra-input-range``): values beyond it by more
        than the reader's tolerance are then an error; False when it is the training
        record's own minimum and maximum (a new record may go beyond it).
    """

    column: str | int
    name: str
    unit: str
    range: tuple[float, float]
    range_given: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {
            "column": self.column,
            "name": self.name,
            "unit": self.unit,
            "range": [float(self.range[0]), float(self.range[1])],
            "range_given": bool(self.range_given),
        }


_EXTRA_FIELDS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "column": (_column, "a column name or a 0-based position"),
    "name": (_text(1000), "a column name"),
    "unit": (_text(20), "a unit name"),
    "range": (_range, "two different finite numbers [LO, HI]"),
    "range_given": (lambda v: isinstance(v, bool), "true or false"),
}


@dataclass(frozen=True)
class DataMapping:
    """How the model's training record was read, to read the valve's next records the same way.

    Attributes
    ----------
    read_options : mapping
        The read options (names of :data:`MAPPED_OPTIONS`) that reproduce the
        training normalisation: ``input_range``, ``output_range`` and ``dt`` are
        the ones in effect (given, or found from the unit and the time stamps).
    input_name, output_name : str
        The columns found for the input and the position in the training file.
    input_unit, output_unit : str
        The units in effect (``%``, ``kPa``, ``fraction`` ...).
    train, validation : TrainingRecord or None
        The records the model was trained and validated on.
    extra_inputs : tuple of ExtraInput
        The extra measured inputs of a multi-input model, in the model's order
        (empty for a single-input model).
    """

    read_options: Mapping[str, Any]
    input_name: str
    output_name: str
    input_unit: str
    output_unit: str
    train: TrainingRecord | None = None
    validation: TrainingRecord | None = None
    extra_inputs: tuple[ExtraInput, ...] = ()

    def __post_init__(self) -> None:
        try:
            check_mapping(self.to_dict(), "DataMapping")
        except ModelFileError as exc:
            raise ParameterError(str(exc)) from None

    def to_dict(self) -> dict[str, Any]:
        opts = dict(self.read_options)
        for k in ("input_range", "output_range", "missing_values"):
            if opts.get(k) is not None:
                opts[k] = list(opts[k])
        return {
            "read_options": opts,
            "input_name": self.input_name,
            "output_name": self.output_name,
            "input_unit": self.input_unit,
            "output_unit": self.output_unit,
            "train": None if self.train is None else self.train.to_dict(),
            "validation": None if self.validation is None else self.validation.to_dict(),
            **(
                {"extra_inputs": [e.to_dict() for e in self.extra_inputs]}
                if self.extra_inputs
                else {}
            ),
        }

    @classmethod
    def from_dict(cls, d: Any, name: str = "model", where: str = "data") -> DataMapping:
        """The mapping of a model file's ``data`` section, every field checked.

        Raises
        ------
        ModelFileError
            Naming ``name`` and the field (``data.read_options.input_range``).
        """
        check_mapping(d, name, where)
        opts = dict(d["read_options"])
        for k in ("input_range", "output_range"):
            if opts.get(k) is not None:
                opts[k] = (float(opts[k][0]), float(opts[k][1]))
        opts["missing_values"] = tuple(opts["missing_values"])
        opts["dt"] = float(opts["dt"])
        recs = [None if d[k] is None else TrainingRecord(**d[k]) for k in ("train", "validation")]
        extra = tuple(
            ExtraInput(
                column=e["column"],
                name=e["name"],
                unit=e["unit"],
                range=(float(e["range"][0]), float(e["range"][1])),
                range_given=e["range_given"],
            )
            for e in d.get("extra_inputs", ())
        )
        return cls(
            read_options=opts,
            input_name=d["input_name"],
            output_name=d["output_name"],
            input_unit=d["input_unit"],
            output_unit=d["output_unit"],
            train=recs[0],
            validation=recs[1],
            extra_inputs=extra,
        )


_RECORD_FIELDS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "file": (_opt(_text(4096)), "a file name or null"),
    "samples": (_count, "an integer >= 0"),
    "start_s": (_number, "a finite number of seconds"),
    "end_s": (_number, "a finite number of seconds"),
    "start_time": (_opt(_text(64)), "an ISO 8601 date-time or null"),
    "end_time": (_opt(_text(64)), "an ISO 8601 date-time or null"),
}


def _fields(
    d: Any,
    spec: Mapping[str, tuple[Callable[[Any], bool], str]],
    name: str,
    where: str,
) -> None:
    if not isinstance(d, dict):
        raise ModelFileError(f"{name}: field '{where}' must be an object")
    unknown = sorted(set(d) - set(spec))
    if unknown:
        raise ModelFileError(f"{name}: field '{where}.{unknown[0]}' is not a known field")
    for key, (ok, wants) in spec.items():
        if key not in d:
            raise ModelFileError(f"{name}: missing field '{where}.{key}'")
        if not ok(d[key]):
            raise ModelFileError(
                f"{name}: field '{where}.{key}' must be {wants}, got {_short(d[key])}"
            )


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def check_mapping(d: Any, name: str, where: str = "data") -> None:
    """Check a ``data`` section field by field; raise :class:`ModelFileError` naming the field."""
    text = _text(1000)
    top: dict[str, tuple[Callable[[Any], bool], str]] = {
        "read_options": (lambda v: isinstance(v, dict), "an object"),
        "input_name": (text, "a column name"),
        "output_name": (text, "a column name"),
        "input_unit": (_text(20), "a unit name"),
        "output_unit": (_text(20), "a unit name"),
        "train": (lambda v: v is None or isinstance(v, dict), "an object or null"),
        "validation": (lambda v: v is None or isinstance(v, dict), "an object or null"),
    }
    if isinstance(d, dict) and "extra_inputs" in d:  # multi-input models only (version 4)
        top["extra_inputs"] = (
            lambda v: isinstance(v, list) and 1 <= len(v) <= 16,
            "a list of 1..16 objects",
        )
    _fields(d, top, name, where)
    _fields(d["read_options"], MAPPED_OPTIONS, name, f"{where}.read_options")
    for k in ("train", "validation"):
        if d[k] is not None:
            _fields(d[k], _RECORD_FIELDS, name, f"{where}.{k}")
    for i, e in enumerate(d.get("extra_inputs", ())):
        _fields(e, _EXTRA_FIELDS, name, f"{where}.extra_inputs[{i}]")
