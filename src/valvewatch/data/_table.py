"""A file's table before it becomes a record: cells, column names and where each row came from."""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

__all__ = ["RawTable"]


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
        ``"csv"``, ``"processdata"``, ``"parquet"`` or ``"mat"``.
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
