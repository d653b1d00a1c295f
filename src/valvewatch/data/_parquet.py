"""Parquet tables (through pyarrow)."""

from __future__ import annotations

from pathlib import Path

from .._errors import DataError
from ._size import check_parquet_size
from ._table import RawTable

__all__ = ["read_parquet_table"]


def read_parquet_table(path: Path, name: str) -> RawTable:
    """Read a Parquet file into a :class:`RawTable`; any failure becomes a :class:`DataError`."""
    check_parquet_size(path, name)  # from the footer, before any column is read
    import pandas as pd

    try:
        df = pd.read_parquet(path)
    except Exception as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise DataError(f"{name}: cannot be read as a Parquet file ({first[:160]})") from exc
    names = tuple(str(c) for c in df.columns)
    df = df.reset_index(drop=True)
    df.columns = pd.RangeIndex(df.shape[1])
    return RawTable(frame=df, names=names, source=name, file_format="parquet")
