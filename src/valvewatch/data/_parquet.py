"""Parquet tables (through pyarrow).

A file whose columns are all float64 or int64 with no missing cell (what ``simulate``
and most numeric exports write) becomes a :class:`NumericTable`, read row group by row
group into one array per column: the peak is the columns themselves plus one row group,
not a pyarrow table and a pandas copy of it besides (20 M samples of three columns:
about 480 MiB instead of 1.6 GiB). Any other file (date-times, text, missing cells, a
stored pandas index) is read by pandas as a whole, as before.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._size import check_parquet_size
from ._table import NumericTable, RawTable

__all__ = ["read_parquet_table"]


def _unreadable(name: str, exc: Exception) -> DataError:
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    return DataError(f"{name}: cannot be read as a Parquet file ({first[:160]})")


def _plain_numbers(pf: Any) -> bool:
    """Whether every column is float64 or int64 with no null, and no pandas index is stored."""
    import pyarrow as pa

    schema = pf.schema_arrow
    if not all(pa.types.is_float64(f.type) or pa.types.is_int64(f.type) for f in schema):
        return False
    meta = (schema.metadata or {}).get(b"pandas")
    if meta is not None and any(isinstance(c, str) for c in json.loads(meta)["index_columns"]):
        return False  # a stored index: pandas makes it the index, not a column
    md = pf.metadata
    for g in range(md.num_row_groups):
        for c in range(md.num_columns):
            stats = md.row_group(g).column(c).statistics
            if stats is None or not stats.has_null_count or stats.null_count != 0:
                return False
    return True


def _columns(pf: Any) -> tuple[NDArray[Any], ...]:
    """The columns, filled row group by row group."""
    import pyarrow as pa

    n = int(pf.metadata.num_rows)
    dtypes = [np.float64 if pa.types.is_float64(f.type) else np.int64 for f in pf.schema_arrow]
    out = [np.empty(n, dtype=d) for d in dtypes]
    at = 0
    for g in range(pf.metadata.num_row_groups):
        part = pf.read_row_group(g)
        k = part.num_rows
        for c, col in enumerate(part.columns):
            out[c][at : at + k] = col.to_numpy()
        at += k
        del part
    if at != n:
        raise DataError(f"the row groups hold {at} rows, the footer says {n}")
    return tuple(out)


def read_parquet_table(path: Path, name: str) -> RawTable:
    """Read a Parquet file into a :class:`RawTable`; any failure becomes a :class:`DataError`."""
    check_parquet_size(path, name)  # from the footer, before any column is read
    try:
        import pyarrow.parquet as pq

        pf = pq.ParquetFile(path)
        if _plain_numbers(pf):
            names = tuple(str(f.name) for f in pf.schema_arrow)
            cols = _columns(pf)
            return NumericTable(
                None,  # type: ignore[arg-type]  # the frame, made on demand
                names=names, source=name, file_format="parquet", columns=cols,
            )  # fmt: skip
    except Exception as exc:
        raise _unreadable(name, exc) from exc
    import pandas as pd

    try:
        df = pd.read_parquet(path)
    except Exception as exc:
        raise _unreadable(name, exc) from exc
    names = tuple(str(c) for c in df.columns)
    df = df.reset_index(drop=True)
    df.columns = pd.RangeIndex(df.shape[1])
    return RawTable(frame=df, names=names, source=name, file_format="parquet")
