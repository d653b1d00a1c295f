"""A file's table before it becomes a record: cells, column names and where each row came from."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["NumericTable", "RawTable"]


@dataclass
class RawTable:
    """The cells of a file with its header, as read by one of the format readers.

    Parameters
    ----------
    frame : DataFrame
        The cells; columns are labelled by position ``0..n-1`` (names may repeat in
        a file, positions never do); the index is the 0-based data row in the file.
    names : tuple of str
        The header's column names (or ``"0"``, ``"1"``, ... when there is none).
    source : str
        The file, for messages.
    file_format : str
        The name of the file's format, set by the reader that made the table (each
        format module of this package names its own, e.g. ``"csv"``, ``"parquet"``).
    first_line : int or None
        1-based line of the file that holds data row 0 (text files only).
    """

    frame: pd.DataFrame
    names: tuple[str, ...]
    source: str
    file_format: str
    first_line: int | None = None
    has_header: bool = True
    delimiter: str | None = None
    decimal: str | None = None
    header_line: int | None = None
    skipped_lines: tuple[int, ...] = ()
    blank_rows: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def n_rows(self) -> int:
        """Number of data rows."""
        return len(self.frame)

    def row_ids(self) -> NDArray[np.int64]:
        """The 0-based data row in the file of each row of the table."""
        return self.frame.index.to_numpy(dtype=np.int64)

    def numeric_columns(self) -> tuple[NDArray[Any], ...] | None:
        """The columns as arrays when every cell is a number (a :class:`NumericTable`)."""
        return None

    def where(self, row: int) -> str:
        """Where data row ``row`` (0-based) is in the file: ``"line 12"`` or ``"row 11"``."""
        if self.first_line is not None:
            return f"line {self.first_line + int(row)}"
        unit = "sample" if self.file_format == "mat" else "row"
        return f"{unit} {int(row) + 1}"

    def label(self, col: int) -> str:
        """How a column is named in messages: ``'CV [%]'`` or ``column 3``."""
        name = self.names[col]
        return f"'{name}'" if self.has_header else f"column {col}"


@dataclass
class NumericTable(RawTable):
    """A table whose cells are all numbers, held as one array per column.

    The columns are what pandas' parser gives for the same cells (int64 where every
    cell of a column is an integer, else float64; rows 0..n-1); :attr:`frame` is made
    from them only when some reader asks for it, so a plain record is read without
    importing pandas.
    """

    columns: tuple[NDArray[Any], ...] = ()

    @property  # type: ignore[misc]  # the field, made on demand
    def frame(self) -> pd.DataFrame:
        made = self.__dict__.get("_frame")
        if made is None:
            import pandas as pd

            made = pd.DataFrame(dict(enumerate(self.columns)))
            made.columns = pd.RangeIndex(len(self.columns))
            self.__dict__["_frame"] = made
        return made

    @frame.setter
    def frame(self, value: pd.DataFrame | None) -> None:
        self.__dict__["_frame"] = value

    @property
    def n_rows(self) -> int:
        return int(self.columns[0].size) if self.columns else 0

    def row_ids(self) -> NDArray[np.int64]:
        return np.arange(self.n_rows, dtype=np.int64)

    def numeric_columns(self) -> tuple[NDArray[Any], ...] | None:
        return self.columns
