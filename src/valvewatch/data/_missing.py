"""Missing values and historian status texts in numeric columns.

Historians write a status text where a value could not be read ("Bad", "I/O
Timeout", "Shutdown", "Comm Fail", ...). Those cells, empty cells and the usual
NaN spellings are read as missing and counted; any other text in a numeric column
is an error that names the line and the column.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._table import RawTable

__all__ = ["MISSING_TOKENS", "STATUS_TEXTS", "is_missing_token", "numeric_column"]

#: Spellings of "no value", compared case-insensitively after stripping blanks.
MISSING_TOKENS = frozenset(
    {"", "nan", "-nan", "na", "n/a", "#n/a", "null", "none", "-", "--", "?", "#value!"}
)
#: Status texts of common plant historians (OSIsoft PI digital states, OPC quality
#: names, DCS exports), compared case-insensitively; any text starting with "bad"
#: counts too.
STATUS_TEXTS = frozenset(
    {
        "bad",
        "bad input",
        "bad output",
        "bad quality",
        "bad data",
        "i/o timeout",
        "io timeout",
        "timeout",
        "shutdown",
        "intf shut",
        "comm fail",
        "comm failure",
        "communication failure",
        "no data",
        "no sample",
        "no result",
        "calc failed",
        "calc off",
        "calc timeout",
        "scan off",
        "scan timeout",
        "pt created",
        "configure",
        "not connected",
        "out of service",
        "invalid",
        "invalid data",
        "error",
        "failed",
        "over range",
        "under range",
        "over rng",
        "under rng",
        "arc off-line",
        "offline",
        "off-line",
        "stale",
        "uncertain",
        "questionable",
        "disconnected",
        "maintenance",
        "overflow",
    }
)


def is_missing_token(text: str, extra: Iterable[str] = ()) -> bool:
    """True if ``text`` means "no value": empty, a NaN spelling or a status text."""
    t = text.strip().lower()
    return (
        t in MISSING_TOKENS
        or t in STATUS_TEXTS
        or t.startswith("bad")
        or t in {e.strip().lower() for e in extra}
    )


def _status_label(text: str) -> str:
    t = text.strip()
    return "empty" if t == "" else ("NaN" if t.lower() in MISSING_TOKENS else t)


def numeric_column(
    table: RawTable,
    col: int,
    *,
    rows: NDArray[np.bool_] | None = None,
    missing_values: Iterable[str] = (),
    counts: dict[str, int] | None = None,
) -> NDArray[np.float64]:
    """The numbers of column ``col``, with NaN where a cell is missing.

    Parameters
    ----------
    table : RawTable
        The file's cells.
    col : int
        Column position.
    rows : ndarray of bool, optional
        Only these rows (a tag's rows in a long table).
    missing_values : iterable of str
        More texts to read as missing.
    counts : dict, optional
        Updated with the number of cells per missing text (``"empty"``, ``"Bad"``, ...).

    Raises
    ------
    DataError
        Text that is neither a number nor a missing or status text, or a value that
        is not finite; the message names the line and the column.
    """
    numeric = table.numeric_columns()
    if numeric is not None:  # plain numbers: finite, none missing
        # float64 columns as they are (a copy would double a long record's signals)
        return (numeric[col] if rows is None else numeric[col][rows]).astype(np.float64, copy=False)
    import pandas as pd

    s = table.frame[col]
    if rows is not None:
        s = s[rows]
    extra = tuple(missing_values)
    if pd.api.types.is_bool_dtype(s.dtype):
        values = s.to_numpy(dtype=np.float64)
    elif pd.api.types.is_numeric_dtype(s.dtype):
        values = s.to_numpy(dtype=np.float64, na_value=np.nan)
        n_nan = int(np.count_nonzero(np.isnan(values)))
        if n_nan and counts is not None:
            counts["empty"] = counts.get("empty", 0) + n_nan
    elif pd.api.types.is_datetime64_any_dtype(s.dtype):
        raise DataError(
            f"{table.source}: column {table.label(col)} holds date-times, not numbers; "
            "is it the time column?"
        )
    else:
        text = s.astype("string")
        cleaned = text.str.strip()
        if table.decimal == ",":
            cleaned = cleaned.str.replace(",", ".", regex=False)
        values = pd.to_numeric(cleaned, errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan)
        failed = np.isnan(values)
        if failed.any():
            raw = text[failed].fillna("")
            ok = raw.map(lambda t: is_missing_token(str(t), extra)).to_numpy(dtype=bool)
            if not ok.all():
                k = int(np.flatnonzero(~ok)[0])
                row = raw.index[k]
                cell = str(raw.iloc[k])
                shown = cell if len(cell) <= 40 else cell[:37] + "..."
                raise DataError(
                    f"{table.source}: {table.where(row)}, column {table.label(col)}: "
                    f"not a number ({shown!r}); if it means no value, add it with "
                    "missing_values"
                )
            if counts is not None:
                for label, n in raw.map(_status_label).value_counts().items():
                    counts[str(label)] = counts.get(str(label), 0) + int(n)
    inf = np.isinf(values)
    if inf.any():
        k = int(np.flatnonzero(inf)[0])
        raise DataError(
            f"{table.source}: {table.where(s.index[k])}, column {table.label(col)}: "
            f"value {values[k]} is not finite"
        )
    return values
