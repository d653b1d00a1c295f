"""The loop manifest: one CSV row per control loop, checked whole before any work starts.

Columns: ``loop`` (the loop's name, also used for file names: letters, digits, ``.``,
``_``, ``-``), ``path`` (its record: one file, or a glob that matches one file,
relative to the manifest) and, optionally, the read options of ``valvewatch
loop-check`` under their flag names without the dashes (:data:`LOOP_COLUMNS`:
``op-col``, ``pv-col``, ``sp-col``, ``mode-col``, ``position-col``, ``time-col``,
``loop-type``, ``op-range``, ``auto-modes``, ``dt``, ``layout``, ``delimiter``). An
empty cell means the command's default. The checks and their messages are the valve
manifest's (:func:`~valvewatch.fleet.read_manifest`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._errors import ParameterError
from ..data import AUTO_MODES, LOOP_TYPES, LoopRecord, ReadOptions, read_loop
from ._columns import READ_COLUMNS, field_of, manifest_row_model
from ._manifest import ManifestProblem, check_cells, check_manifest

__all__ = ["LOOP_COLUMNS", "LOOP_MANIFEST_COLUMNS", "LoopManifest", "LoopRow", "read_loop_manifest"]


def _column(name: str) -> tuple[str, Callable[[str], Any]]:
    return READ_COLUMNS[name]


def _loop_type(text: str) -> str:
    if text not in LOOP_TYPES:
        raise ValueError("expected one of " + ", ".join(LOOP_TYPES))
    return text


def _modes(text: str) -> tuple[str, ...]:
    modes = tuple(t.strip() for t in text.split(",") if t.strip())
    if not modes:
        raise ValueError("expected M,M,... (the mode values that mean automatic)")
    return modes


def _layout(text: str) -> str:
    if text not in ("auto", "wide", "long"):
        raise ValueError("expected one of auto, wide, long")
    return text


_TEXT = READ_COLUMNS["tag-col"][1]
_RANGE = READ_COLUMNS["input-range"][1]

#: ``read_loop`` arguments: manifest column -> (argument of read_loop, converter).
LOOP_ARGUMENTS: dict[str, tuple[str, Callable[[str], Any]]] = {
    "op-col": ("op_col", _TEXT),
    "pv-col": ("pv_col", _TEXT),
    "sp-col": ("sp_col", _TEXT),
    "mode-col": ("mode_col", _TEXT),
    "position-col": ("position_col", _TEXT),
    "loop-type": ("loop_type", _loop_type),
    "op-range": ("op_range", _RANGE),
    "auto-modes": ("auto_modes", _modes),
}
#: :class:`~valvewatch.data.ReadOptions` fields: manifest column -> (field, converter),
#: the valve manifest's converters.
LOOP_READ_COLUMNS: dict[str, tuple[str, Callable[[str], Any]]] = {
    "time-col": _column("time-col"),
    "dt": _column("dt"),
    "layout": ("layout", _layout),
    "delimiter": _column("delimiter"),
}
#: Every option column of a loop manifest (the flags of ``valvewatch loop-check``).
LOOP_COLUMNS: dict[str, tuple[str, Callable[[str], Any]]] = {
    **LOOP_ARGUMENTS,
    **LOOP_READ_COLUMNS,
}
#: Every column a loop manifest may have.
LOOP_MANIFEST_COLUMNS: tuple[str, ...] = ("loop", "path", *LOOP_COLUMNS)
_KNOWN = frozenset(LOOP_MANIFEST_COLUMNS)


@functools.cache
def loop_row_model() -> Any:
    """The pydantic model of one loop-manifest row (see :func:`manifest_row_model`)."""
    return manifest_row_model("LoopManifestRow", "loop", LOOP_COLUMNS)


@dataclass(frozen=True)
class LoopRow:
    """One loop of a loop manifest, checked.

    Parameters
    ----------
    loop : str
        The loop's name (it names its files).
    file : str
        Its record, absolute.
    arguments : mapping of str to object
        The ``read_loop`` arguments given (``op_col``, ``loop_type`` ...).
    read : ReadOptions
        How to read the file (time column, sample time, layout, delimiter).
    line : int
        Its line in the manifest (1 = header).
    cells : mapping of str to str
        The non-empty cells but the name, as written, for the option hash.
    """

    loop: str
    file: str
    arguments: Mapping[str, Any]
    read: ReadOptions
    line: int = 0
    cells: Mapping[str, str] = field(default_factory=dict)

    @property
    def files(self) -> tuple[str, ...]:
        return (self.file,)

    def options_hash(self, *keys: str) -> str:
        """SHA-256 (hex, 16 digits) of the row's cells and ``keys``: changes when an option does."""
        doc = json.dumps([sorted(self.cells.items()), list(keys)])
        return hashlib.sha256(doc.encode()).hexdigest()[:16]

    def record(self) -> LoopRecord:
        """The loop's record, read as ``valvewatch loop-check`` reads it with these options."""
        kwargs = {"auto_modes": AUTO_MODES, **self.arguments}
        return read_loop(self.file, options=self.read, **kwargs)


@dataclass(frozen=True)
class LoopManifest:
    """A checked loop manifest: its path and its loops in file order."""

    path: str
    loops: tuple[LoopRow, ...]

    def __len__(self) -> int:
        return len(self.loops)


def read_loop_manifest(path: str | os.PathLike[str]) -> LoopManifest:
    """Read and check a loop manifest; every problem of every row is reported at once.

    Parameters
    ----------
    path : path-like
        The manifest CSV (UTF-8, with a header ``loop,path,...``).

    Returns
    -------
    LoopManifest

    Raises
    ------
    DataError
        The manifest cannot be read, or has no ``loop`` / ``path`` column or no row.
    ManifestError
        Any cell is wrong: an unknown column, a duplicate or malformed loop name, a
        path that matches no file or several, a value an option does not accept;
        ``problems`` has them all, each with its line, column and value.
    """
    p, loops = check_manifest(path, "loop", LOOP_MANIFEST_COLUMNS, _check_row)
    return LoopManifest(str(p), tuple(loops))


def _check_row(
    line: int,
    cells: dict[str, str],
    base: Path,
    seen: dict[str, int],
    problems: list[ManifestProblem],
) -> LoopRow | None:
    n_before = len(problems)

    def bad(col: str, msg: str) -> None:
        problems.append(ManifestProblem(line, col, cells.get(col, ""), msg))

    row, files = check_cells(
        line, cells, base, seen, problems, name_col="loop", model=loop_row_model(), known=_KNOWN
    )
    if len(files) > 1:
        bad("path", f"the glob matches {len(files)} files; a loop's record is one file")
    if row is None:
        return None
    read = {d: getattr(row, field_of(c)) for c, (d, _) in LOOP_READ_COLUMNS.items()}
    opts: ReadOptions | None = None
    try:
        opts = ReadOptions(**{k: v for k, v in read.items() if v is not None})
    except ParameterError as exc:
        named = {exc.parameter, *exc.params} - {None}
        cols = [c for c, (d, _) in LOOP_READ_COLUMNS.items() if d in named] or ["dt"]
        bad(cols[0], str(exc))
    if len(problems) > n_before or opts is None:
        return None
    args = {a: getattr(row, field_of(c)) for c, (a, _) in LOOP_ARGUMENTS.items()}
    kept = {k: v for k, v in cells.items() if v and k != "loop"}
    given = {k: v for k, v in args.items() if v is not None}
    return LoopRow(cells["loop"], files[0], given, opts, line, kept)
