"""The columns of a fleet manifest and the declarative model of one row.

Each column is a data-layout option (:data:`READ_COLUMNS`, the fields of
:class:`~valvewatch.data.ReadOptions`) or a training setting (:data:`TRAIN_COLUMNS`,
the fields of :class:`~valvewatch.pipeline.TrainingSettings`) under its flag name
without the dashes, with the converter that reads its cell's text. :func:`row_model`
is the pydantic model of a row built from these tables; its errors are located by
column (:func:`problems_of`).
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable
from typing import Annotated, Any

from ..data import LAYOUTS, UNIT_RANGES
from ..pipeline import TrainingSettings

__all__ = [
    "KNOWN_COLUMNS",
    "MANIFEST_COLUMNS",
    "READ_COLUMNS",
    "TRAIN_COLUMNS",
    "TrainOptions",
    "field_of",
    "manifest_row_model",
    "name_checker",
    "problems_of",
    "row_model",
]

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


# --- cell converters: text -> value, ValueError with what was expected --------------------


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError("expected a number") from None
    if not math.isfinite(v):
        raise ValueError("expected a finite number")
    return v


def _positive(text: str) -> float:
    v = _number(text)
    if v <= 0:
        raise ValueError("expected a positive number")
    return v


def _nonneg(text: str) -> float:
    v = _number(text)
    if v < 0:
        raise ValueError("expected a number >= 0")
    return v


def _int(text: str, low: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise ValueError(f"expected a whole number >= {low}") from None
    if v < low:
        raise ValueError(f"expected a whole number >= {low}")
    return v


def _open_fraction(text: str) -> float:
    v = _number(text)
    if not 0 < v < 1:
        raise ValueError("expected a fraction in (0, 1)")
    return v


def _range(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise ValueError("expected LO,HI (two numbers)")
    lo, hi = (_number(p.strip()) for p in parts)
    if lo == hi:
        raise ValueError("LO and HI must differ")
    return lo, hi


def _choice(*allowed: str) -> Callable[[str], str]:
    def conv(text: str) -> str:
        if text not in allowed:
            raise ValueError("expected one of " + ", ".join(allowed))
        return text

    return conv


def _text(text: str) -> str:
    return text


def _texts(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def _ranges(text: str) -> tuple[tuple[float, float], ...]:
    """``LO,HI;LO,HI;...``: one range per extra input column."""
    return tuple(_range(p.strip()) for p in text.split(";"))


def _lags(text: str) -> int | str:
    return "same" if text == "same" else _int(text, 1)


def _sigmoids(text: str) -> int | str:
    return "auto" if text == "auto" else _int(text, 0)


def _grid(text: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(p) for p in text.split(","))
    except ValueError:
        raise ValueError("expected N,N,... (whole numbers >= 0)") from None
    if not vals or min(vals) < 0:
        raise ValueError("expected N,N,... (whole numbers >= 0)")
    return vals


_UNITS = tuple(UNIT_RANGES)

#: Data-layout columns: manifest column -> (ReadOptions field, converter).
READ_COLUMNS: dict[str, tuple[str, Callable[[str], Any]]] = {
    "input-col": ("input_col", _text),
    "output-col": ("output_col", _text),
    "time-col": ("time_col", _text),
    "dt": ("dt", _positive),
    "input-range": ("input_range", _range),
    "output-range": ("output_range", _range),
    "input-unit": ("input_unit", _choice(*_UNITS)),
    "output-unit": ("output_unit", _choice(*_UNITS)),
    "layout": ("layout", _choice(*LAYOUTS)),
    "tag-col": ("tag_col", _text),
    "value-col": ("value_col", _text),
    "quality-col": ("quality_col", _text),
    "delimiter": ("delimiter", _text),
    "decimal": ("decimal", _choice(".", ",")),
    "mat-var": ("mat_var", _text),
    "mat-channels": ("mat_channels", _text),
    "max-gap": ("max_gap", _positive),
    "resample": ("resample", _text),
    "duplicates": ("duplicates", _text),
    "missing-values": ("missing_values", _texts),
    "time-format": ("time_format", _text),
    "start": ("start", _nonneg),
    "end": ("end", _positive),
}


#: The training options of one valve: the one settings type of ``valvewatch train``, whose
#: defaults an empty cell takes (the same as the command's flags).
TrainOptions = TrainingSettings


def _order(low: int) -> Callable[[str], int | str]:
    def conv(text: str) -> int | str:
        return "auto" if text == "auto" else _int(text, low)

    return conv


#: Training columns: manifest column -> (TrainOptions field, converter).
TRAIN_COLUMNS: dict[str, tuple[str, Callable[[str], Any]]] = {
    "sigmoids": ("sigmoids", _sigmoids),
    "sigmoid-grid": ("sigmoid_grid", _grid),
    "na": ("na", _order(1)),
    "nb": ("nb", _order(1)),
    "nk": ("nk", _order(0)),
    "n-du": ("n_du", _order(0)),
    "starts": ("starts", lambda t: _int(t, 1)),
    "average": ("average", lambda t: _int(t, 1)),
    "seed": ("seed", lambda t: _int(t, 0)),
    "val-fraction": ("val_fraction", _open_fraction),
    "false-alarm-rate": ("false_alarm_rate", _open_fraction),
    "calibration": ("calibration", _choice("tolerance", "conformal")),
    "references": ("references", lambda t: _int(t, 0)),
    "train-start": ("train_start", _nonneg),
    "train-end": ("train_end", _positive),
    "extra-input-col": ("extra_input_col", _texts),
    "extra-input-range": ("extra_input_range", _ranges),
    "extra-input-lags": ("extra_input_lags", _lags),
}

#: Every column a manifest may have.
MANIFEST_COLUMNS: tuple[str, ...] = ("valve", "path", *READ_COLUMNS, *TRAIN_COLUMNS)
KNOWN_COLUMNS = frozenset(MANIFEST_COLUMNS)


def name_checker(noun: str) -> Callable[[str], str]:
    """The converter of a manifest's name column (``valve``, ``loop``): a name that can
    name files."""

    def conv(text: str) -> str:
        if not text:
            raise ValueError(f"empty {noun} name")
        if not _NAME.match(text):
            raise ValueError(
                f"a {noun} name has only letters, digits, '.', '_' and '-' (it names files)"
            )
        return text

    return conv


def _path(text: str) -> str:
    if not text:
        raise ValueError("empty path")
    return text


def field_of(column: str) -> str:
    """The row model's field of a manifest column (``false-alarm-rate``: ``false_alarm_rate``)."""
    return column.replace("-", "_")


def _end_after_start(cls: Any, end: Any, info: Any) -> Any:
    """``train-end`` must be after ``train-start`` (when both are given and valid)."""
    start = info.data.get("train_start")
    if end is not None and start is not None and end <= start:
        raise ValueError(f"must be after train-start ({start:g})")
    return end


def _one_range_per_column(cls: Any, ranges: Any, info: Any) -> Any:
    """``extra-input-range`` has one ``LO,HI`` per ``extra-input-col``."""
    cols = info.data.get("extra_input_col")
    n_extra = 0 if cols is None else len(cols)
    if ranges is not None and len(ranges) != n_extra:
        raise ValueError(f"expected one LO,HI per extra-input-col ({n_extra}), ';' between")
    return ranges


@functools.cache
def row_model() -> Any:
    """The declarative model of one manifest row (pydantic): one field per column, each
    cell's text checked and converted by the column's converter (an empty cell: the
    field's default, None, which leaves the option's default), the checks across cells
    on the later cell of each pair; a :class:`pydantic.ValidationError` locates each problem by its
    field, which :func:`problems_of` says as the column."""
    from pydantic import field_validator

    return manifest_row_model(
        "ManifestRow",
        "valve",
        {**READ_COLUMNS, **TRAIN_COLUMNS},
        {
            "_end": field_validator("train_end")(_end_after_start),
            "_ranges": field_validator("extra_input_range")(_one_range_per_column),
        },
    )


def manifest_row_model(
    title: str,
    name_col: str,
    columns: dict[str, tuple[str, Callable[[str], Any]]],
    validators: dict[str, Any] | None = None,
) -> Any:
    """A pydantic model of one row of a manifest whose rows are named by ``name_col``
    and have a ``path`` and the option ``columns`` (column -> (option, converter))."""
    from pydantic import BeforeValidator, ConfigDict, Field, create_model

    fields: dict[str, Any] = {
        name_col: (Annotated[str, BeforeValidator(name_checker(name_col))], Field(...)),
        "path": (Annotated[str, BeforeValidator(_path)], Field(...)),
    }
    for col, (_, conv) in columns.items():
        fields[field_of(col)] = (Annotated[Any, BeforeValidator(conv)], Field(None, alias=col))
    return create_model(
        title,
        __config__=ConfigDict(extra="forbid", frozen=True, populate_by_name=True),
        __validators__=validators or {},
        **fields,
    )


def problems_of(exc: Any, name_col: str = "valve") -> list[tuple[str, str]]:
    """(column, message) of each error of a row model's ValidationError (a field's
    name said as its column: ``op_col`` is ``op-col``)."""
    out = []
    for e in exc.errors():
        loc = e.get("loc") or ()
        col = str(loc[0] if loc else name_col)
        msg = str(e.get("msg", ""))
        msg = msg.removeprefix("Value error, ")
        out.append((col.replace("_", "-") if col not in KNOWN_COLUMNS else col, msg))
    return out
