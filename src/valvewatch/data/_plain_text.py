"""The commonest text table, read without pandas: a header, then numbers only.

pandas' parser is fast, but importing pandas takes longer than reading a record of
10 000 samples. A table of plain numbers (no quotes, no blanks, no missing or
status cells, no spaces, a decimal point, ``\\n`` line ends, every line as wide as
the header) is read here with numpy into the columns pandas would give: int64
where every cell of a column is an integer literal, else float64. Anything else is
left to pandas (:func:`plain_columns` returns None).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_PLAIN_BYTES", "plain_columns"]

#: Larger files go to pandas: its parser is faster there and its import cost is small
#: beside the read; this path's lists of cells would use much memory.
MAX_PLAIN_BYTES = 8 * 1024 * 1024

_NUMBER_CHARS = "0123456789.+-eE"
_INT_DIGITS = 18  # an integer literal this long fits int64 whatever its digits


#: ``text.translate(_OTHER_CHARS[d])`` keeps what is not a number, ``d`` or a line end.
_OTHER_CHARS = {d: str.maketrans("", "", _NUMBER_CHARS + d + "\n") for d in (",", ";", "\t")}
#: ``text.translate(_NOT_INT)`` keeps the characters that make a number not an integer.
_NOT_INT = {c: None for c in range(128) if chr(c) not in ".eE"}


def plain_columns(
    path: Path, *, delimiter: str, decimal: str, data_line: int, n_fields: int, encoding: str
) -> tuple[NDArray[Any], ...] | None:
    """The columns of a text table of plain numbers, or None if it is anything else.

    Parameters
    ----------
    path : Path
        The file.
    delimiter, decimal : str
        The layout found by sniffing the file.
    data_line : int
        0-based line of the first data row.
    n_fields : int
        Fields of the header (every data line must have as many).
    encoding : str
        The file's text encoding (the data rows must be ASCII in it).
    """
    ok = delimiter in _OTHER_CHARS and decimal == "." and n_fields >= 2
    if not ok or encoding.startswith("utf-16") or path.stat().st_size > MAX_PLAIN_BYTES:
        return None
    data = path.read_bytes()
    if b'"' in data or b"\r" in data:
        return None
    start = 0
    for _ in range(data_line):
        start = data.find(b"\n", start) + 1
        if start == 0:
            return None
    body = data[start:]
    if not body.isascii():
        return None
    text = body.decode("ascii")
    text = text[:-1] if text.endswith("\n") else text
    if not text or text.translate(_OTHER_CHARS[delimiter]):
        return None
    lines = text.split("\n")
    if any(line.count(delimiter) != n_fields - 1 for line in lines):
        return None
    cells = text.replace("\n", delimiter).split(delimiter)
    columns: list[NDArray[Any]] = []
    try:
        for c in range(n_fields):
            column = cells[c::n_fields]
            integer = not "".join(column).translate(_NOT_INT)
            if integer and max(map(len, column)) <= _INT_DIGITS:
                columns.append(np.array([int(v) for v in column], dtype=np.int64))
            else:
                values = np.array([float(v) for v in column], dtype=np.float64)
                if not np.all(np.isfinite(values)):
                    return None
                columns.append(values)
    except ValueError:  # an empty cell, or a token such as '1-2' or 'e5'
        return None
    return tuple(columns)
