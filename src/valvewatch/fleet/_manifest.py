"""The fleet manifest: one CSV row per valve, checked whole before any work starts.

Columns: ``valve`` (a name, also used for file names), ``path`` (a data file or a
glob of files in time order, relative to the manifest) and, optionally, any
data-layout or training option of ``valvewatch train`` under its flag name
without the dashes (``input-col``, ``input-range``, ``false-alarm-rate`` ...),
plus ``train-start`` / ``train-end`` (seconds after the record's first sample:
the span ``fleet train`` learns from; ``fleet detect`` scores the whole record).
``extra-input-col`` lists extra measured inputs (``"P1,P2"``, quoted in the CSV) and
``extra-input-range`` their ranges, ``LO,HI;LO,HI``. An empty cell means the default: the training
options are a :class:`~valvewatch.pipeline.TrainingSettings`, whose defaults are
``valvewatch train``'s (orders, size and averaging chosen as by ``train``).
"""

from __future__ import annotations

import csv
import functools
import glob
import hashlib
import json
import math
import os
import re
import stat
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from .._errors import DataError, ParameterError
from ..data import LAYOUTS, UNIT_RANGES, ReadOptions
from ..pipeline import TrainingSettings

__all__ = [
    "MANIFEST_COLUMNS",
    "READ_COLUMNS",
    "TRAIN_COLUMNS",
    "Manifest",
    "ManifestError",
    "ManifestProblem",
    "TrainOptions",
    "ValveRow",
    "read_manifest",
]

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


class ManifestError(DataError):
    """A manifest with problems; :attr:`problems` lists every one of them.

    ``str(error)`` is the one-line summary; each problem is a :class:`ManifestProblem`.
    """

    def __init__(self, summary: str, problems: list[ManifestProblem]) -> None:
        super().__init__(summary)
        self.problems = problems


@dataclass(frozen=True)
class ManifestProblem:
    """One problem: the manifest's line (1 = header), the column, the cell and what is wrong."""

    line: int
    column: str
    value: str
    message: str

    def format(self, manifest: str) -> str:
        return f"{manifest}:{self.line}: column '{self.column}' = {self.value!r}: {self.message}"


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
_KNOWN = frozenset(MANIFEST_COLUMNS)


def _valve_name(text: str) -> str:
    if not text:
        raise ValueError("empty valve name")
    if not _NAME.match(text):
        raise ValueError("a valve name has only letters, digits, '.', '_' and '-' (it names files)")
    return text


def _path(text: str) -> str:
    if not text:
        raise ValueError("empty path")
    return text


def _field(column: str) -> str:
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
    field, which :func:`_problems_of` says as the column."""
    from pydantic import BeforeValidator, ConfigDict, Field, create_model, field_validator

    fields: dict[str, Any] = {
        "valve": (Annotated[str, BeforeValidator(_valve_name)], Field(...)),
        "path": (Annotated[str, BeforeValidator(_path)], Field(...)),
    }
    for col, (_, conv) in {**READ_COLUMNS, **TRAIN_COLUMNS}.items():
        fields[_field(col)] = (Annotated[Any, BeforeValidator(conv)], Field(None, alias=col))
    return create_model(
        "ManifestRow",
        __config__=ConfigDict(extra="forbid", frozen=True, populate_by_name=True),
        __validators__={
            "_end": field_validator("train_end")(_end_after_start),
            "_ranges": field_validator("extra_input_range")(_one_range_per_column),
        },
        **fields,
    )


def _problems_of(exc: Any) -> list[tuple[str, str]]:
    """(column, message) of each error of a row model's ValidationError."""
    out = []
    for e in exc.errors():
        loc = e.get("loc") or ()
        col = str(loc[0] if loc else "valve")
        msg = str(e.get("msg", ""))
        msg = msg.removeprefix("Value error, ")
        out.append((col.replace("_", "-") if col not in _KNOWN else col, msg))
    return out


@dataclass(frozen=True)
class ValveRow:
    """One valve of a manifest, checked.

    Parameters
    ----------
    valve : str
        The valve's name (letters, digits, ``.``, ``_``, ``-``; it names its files).
    files : tuple of str
        Its data files, absolute, in time order (a glob's matches sorted by name).
    read : ReadOptions
        How to read them.
    train : TrainingSettings
        How to train its model (an empty cell: the setting's default, as for ``train``).
    line : int
        Its line in the manifest (1 = header).
    cells : dict of str to str
        The non-empty cells but the name, as written (the path as a pattern), for the
        option hash.
    """

    valve: str
    files: tuple[str, ...]
    read: ReadOptions
    train: TrainingSettings
    line: int = 0
    cells: Mapping[str, str] = field(default_factory=dict)

    def options_hash(self, *keys: str) -> str:
        """SHA-256 (hex, 16 digits) of the row's cells and ``keys``: changes when an option does."""
        doc = json.dumps([sorted(self.cells.items()), list(keys)])
        return hashlib.sha256(doc.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Manifest:
    """A checked manifest: its path and its valves in file order."""

    path: str
    valves: tuple[ValveRow, ...]

    def __len__(self) -> int:
        return len(self.valves)


def _files(base: Path, pattern: str) -> list[str]:
    full = pattern if os.path.isabs(pattern) else str(base / pattern)
    if glob.has_magic(full):
        return sorted(p for p in glob.glob(full) if os.path.isfile(p))
    return [full] if os.path.isfile(full) else []


#: The largest manifest read, bytes (a row is a few hundred bytes: 100 000 valves fit).
MAX_MANIFEST_BYTES = 64 * 2**20
#: The longest cell, characters (a path or a glob, a list of columns).
MAX_CELL_CHARS = 4096


def _rows(p: Path, name: str) -> list[list[str]]:
    """The manifest's rows; a :class:`DataError` naming the file (and line) for a file
    that is not a regular UTF-8 CSV file of at most :data:`MAX_MANIFEST_BYTES` bytes, a
    NUL, or a cell longer than :data:`MAX_CELL_CHARS`."""
    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):
            raise DataError(f"{name}: is not a regular file; give a CSV manifest")
        if st.st_size > MAX_MANIFEST_BYTES:
            raise DataError(
                f"{name}: is larger than the {MAX_MANIFEST_BYTES // 2**20} MiB a manifest may "
                "have; not a fleet manifest"
            )
        with open(p, "rb") as fh:
            raw = fh.read(MAX_MANIFEST_BYTES + 1)
        text = raw.decode("utf-8-sig")
    except FileNotFoundError:
        raise DataError(f"{name}: no such manifest file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{name}: cannot be read as a UTF-8 CSV manifest ({exc})") from None
    if len(raw) > MAX_MANIFEST_BYTES:
        raise DataError(f"{name}: grew beyond {MAX_MANIFEST_BYTES // 2**20} MiB while read")
    lines = text.splitlines()
    for i, line in enumerate(lines, start=1):
        if "\0" in line:
            raise DataError(f"{name}:{i}: the line holds a NUL character; not a CSV manifest")
        if len(line) > MAX_CELL_CHARS * 8:
            raise DataError(
                f"{name}:{i}: the line has {len(line)} characters, more than a manifest "
                f"row may have ({MAX_CELL_CHARS * 8}); not a CSV manifest"
            )
    rows = list(csv.reader(lines))
    for i, row in enumerate(rows, start=1):
        long = [c for c in row if len(c) > MAX_CELL_CHARS]
        if long:
            raise DataError(
                f"{name}:{i}: a cell has {len(long[0])} characters, more than the "
                f"{MAX_CELL_CHARS} a manifest cell may have"
            )
    return rows


def read_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Read and check a fleet manifest; every problem of every row is reported at once.

    Parameters
    ----------
    path : path-like
        The manifest CSV (UTF-8, with a header).

    Returns
    -------
    Manifest

    Raises
    ------
    DataError
        The manifest cannot be read, or has no ``valve`` / ``path`` column or no row.
    ManifestError
        Any cell is wrong: an unknown column, a duplicate or malformed valve name, a
        path that matches no file, a value an option does not accept. ``problems`` has
        them all, each with its line, column and value.
    """
    p = Path(path)
    rows = _rows(p, str(path))
    if not rows or not any(c.strip() for c in rows[0]):
        raise DataError(f"{path}: the manifest is empty; it needs a header with valve,path")
    header = [c.strip() for c in rows[0]]
    problems: list[ManifestProblem] = []
    for col in ("valve", "path"):
        if col not in header:
            raise DataError(f"{path}: the manifest has no '{col}' column (header: {header})")
    for i, col in enumerate(header):
        if col not in MANIFEST_COLUMNS:
            problems.append(
                ManifestProblem(
                    1, col, col, "unknown column; known: " + ", ".join(MANIFEST_COLUMNS)
                )
            )
        elif header.index(col) != i:
            problems.append(ManifestProblem(1, col, col, "column given twice"))
    base = p.parent
    seen: dict[str, int] = {}
    valves: list[ValveRow] = []
    for line, raw in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in raw):
            continue  # blank line
        if len(raw) > len(header):
            problems.append(
                ManifestProblem(line, "", ",".join(raw[len(header) :]), "more cells than columns")
            )
        cells = {h: (raw[i].strip() if i < len(raw) else "") for i, h in enumerate(header)}
        row = _check_row(line, cells, base, seen, problems)
        if row is not None:
            valves.append(row)
    if not valves and not problems:
        raise DataError(f"{path}: the manifest has no valve rows")
    if problems:
        lines = {q.line for q in problems}
        raise ManifestError(
            f"{path}: {len(problems)} problem{'s' if len(problems) != 1 else ''} in "
            f"{len(lines)} line{'s' if len(lines) != 1 else ''} of the manifest; nothing was run",
            problems,
        )
    return Manifest(str(p), tuple(valves))


def _check_row(
    line: int,
    cells: dict[str, str],
    base: Path,
    seen: dict[str, int],
    problems: list[ManifestProblem],
) -> ValveRow | None:
    n_before = len(problems)

    def bad(col: str, msg: str) -> None:
        problems.append(ManifestProblem(line, col, cells.get(col, ""), msg))

    from pydantic import ValidationError

    given = {c: t for c, t in cells.items() if (t or c in ("valve", "path")) and c in _KNOWN}
    try:
        row = row_model().model_validate(given)
    except ValidationError as exc:
        found = _problems_of(exc)
        for col, msg in found:
            bad(col, msg)
        row = None
    name = cells["valve"]
    if row is not None or not any(q.column == "valve" for q in problems[n_before:]):
        if name in seen:
            bad("valve", f"duplicate valve name (also on line {seen[name]})")
        elif name:
            seen[name] = line
    files: list[str] = []
    if cells["path"]:
        files = _files(base, cells["path"])
        if not files:
            what = "no file matches the glob" if glob.has_magic(cells["path"]) else "no such file"
            bad("path", f"{what} (relative to the manifest's folder)")
    order = {c: i for i, c in enumerate(cells)}  # a row's problems in its cells' order
    problems[n_before:] = sorted(problems[n_before:], key=lambda q: order.get(q.column, 0))
    if row is None:
        return None
    read = {d: getattr(row, _field(c)) for c, (d, _) in READ_COLUMNS.items()}
    train = {d: getattr(row, _field(c)) for c, (d, _) in TRAIN_COLUMNS.items()}
    opts: ReadOptions | None = None
    try:
        opts = ReadOptions(**{k: v for k, v in read.items() if v is not None})
    except ParameterError as exc:
        named = {exc.parameter, *exc.params} - {None}
        cols = [c for c, (d, _) in READ_COLUMNS.items() if d in named] or ["start"]
        bad(cols[0], str(exc))
    if len(problems) > n_before or opts is None:
        return None
    tr = TrainingSettings.from_values(train)
    kept = {k: v for k, v in cells.items() if v and k != "valve"}
    return ValveRow(name, tuple(os.path.abspath(f) for f in files), opts, tr, line, kept)
