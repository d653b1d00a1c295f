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
import glob
import hashlib
import json
import os
import stat
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from .._errors import DataError, ParameterError
from ..data import ReadOptions
from ..pipeline import TrainingSettings
from ._columns import (
    KNOWN_COLUMNS,
    MANIFEST_COLUMNS,
    READ_COLUMNS,
    TRAIN_COLUMNS,
    TrainOptions,
    field_of,
    problems_of,
    row_model,
)

__all__ = [
    "MANIFEST_COLUMNS",
    "READ_COLUMNS",
    "TRAIN_COLUMNS",
    "Manifest",
    "ManifestError",
    "ManifestProblem",
    "TrainOptions",
    "ValveRow",
    "check_cells",
    "check_manifest",
    "read_manifest",
]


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
    p, valves = check_manifest(path, "valve", MANIFEST_COLUMNS, _check_row)
    return Manifest(str(p), tuple(valves))


R = TypeVar("R")
#: Checks one row: (line, cells, the manifest's folder, names seen, problems) -> row or None.
RowChecker = Callable[[int, dict[str, str], Path, dict[str, int], list[ManifestProblem]], R | None]


def check_manifest(
    path: str | os.PathLike[str],
    name_col: str,
    columns: Sequence[str],
    check_row: RowChecker[R],
) -> tuple[Path, list[R]]:
    """Read a manifest CSV whose rows are named by ``name_col`` and check it whole.

    The header must have ``name_col`` and ``path`` and only ``columns``; each row is
    given to ``check_row``, which appends its problems. Returns the manifest's path and
    the rows ``check_row`` accepted; a :class:`ManifestError` with every problem of every
    row when there is any (a :class:`DataError` for a file that is no manifest at all).
    """
    p = Path(path)
    rows = _rows(p, str(path))
    if not rows or not any(c.strip() for c in rows[0]):
        raise DataError(f"{path}: the manifest is empty; it needs a header with {name_col},path")
    header = [c.strip() for c in rows[0]]
    problems: list[ManifestProblem] = []
    for col in (name_col, "path"):
        if col not in header:
            raise DataError(f"{path}: the manifest has no '{col}' column (header: {header})")
    for i, col in enumerate(header):
        if col not in columns:
            problems.append(
                ManifestProblem(1, col, col, "unknown column; known: " + ", ".join(columns))
            )
        elif header.index(col) != i:
            problems.append(ManifestProblem(1, col, col, "column given twice"))
    base = p.parent
    seen: dict[str, int] = {}
    found: list[R] = []
    for line, raw in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in raw):
            continue  # blank line
        if len(raw) > len(header):
            problems.append(
                ManifestProblem(line, "", ",".join(raw[len(header) :]), "more cells than columns")
            )
        cells = {h: (raw[i].strip() if i < len(raw) else "") for i, h in enumerate(header)}
        row = check_row(line, cells, base, seen, problems)
        if row is not None:
            found.append(row)
    if not found and not problems:
        raise DataError(f"{path}: the manifest has no {name_col} rows")
    if problems:
        lines = {q.line for q in problems}
        raise ManifestError(
            f"{path}: {len(problems)} problem{'s' if len(problems) != 1 else ''} in "
            f"{len(lines)} line{'s' if len(lines) != 1 else ''} of the manifest; nothing was run",
            problems,
        )
    return p, found


def check_cells(
    line: int,
    cells: dict[str, str],
    base: Path,
    seen: dict[str, int],
    problems: list[ManifestProblem],
    *,
    name_col: str,
    model: Any,
    known: frozenset[str],
) -> tuple[Any, list[str]]:
    """The checks every manifest row has: its cells through the row ``model`` (pydantic;
    None when a cell is wrong), its name not seen before, and its ``path``'s files
    (absolute, sorted); each problem appended to ``problems``, a row's in its cells' order."""
    from pydantic import ValidationError

    n_before = len(problems)

    def bad(col: str, msg: str) -> None:
        problems.append(ManifestProblem(line, col, cells.get(col, ""), msg))

    given = {c: t for c, t in cells.items() if (t or c in (name_col, "path")) and c in known}
    try:
        row = model.model_validate(given)
    except ValidationError as exc:
        for col, msg in problems_of(exc, name_col):
            bad(col, msg)
        row = None
    name = cells[name_col]
    if row is not None or not any(q.column == name_col for q in problems[n_before:]):
        if name in seen:
            bad(name_col, f"duplicate {name_col} name (also on line {seen[name]})")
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
    return row, [os.path.abspath(f) for f in files]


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

    row, files = check_cells(
        line, cells, base, seen, problems, name_col="valve", model=row_model(),
        known=KNOWN_COLUMNS,
    )  # fmt: skip
    if row is None:
        return None
    read = {d: getattr(row, field_of(c)) for c, (d, _) in READ_COLUMNS.items()}
    train = {d: getattr(row, field_of(c)) for c, (d, _) in TRAIN_COLUMNS.items()}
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
    return ValveRow(cells["valve"], tuple(files), opts, tr, line, kept)
