"""A Parquet file of plain numbers is read column by column, row group by row group, into
the record pandas' path gives bit for bit; any other file still goes through pandas."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from valvewatch.data import _parquet as parquet_reader
from valvewatch.data import read_dataset
from valvewatch.data._table import NumericTable


def _frame(n: int = 2000) -> pd.DataFrame:
    t = np.arange(n) * 0.1
    return pd.DataFrame({
        "time_s": t,
        "pressure_kpa": 60.0 + 30.0 * np.sin(t),
        "position": 0.5 + 0.3 * np.sin(t - 0.2),
        "count": np.arange(n, dtype=np.int64),
    })  # fmt: skip


def _same(a, b) -> None:
    for name in ("u", "y", "time_s"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.segments == b.segments and a.dt == b.dt
    assert a.extra.keys() == b.extra.keys()
    for k in a.extra:
        np.testing.assert_array_equal(a.extra[k], b.extra[k])
    assert a.report.rows == b.report.rows and a.report.samples == b.report.samples


def test_plain_numbers_in_several_row_groups_give_pandas_record(tmp_path, monkeypatch) -> None:
    p = tmp_path / "r.parquet"
    pq.write_table(pa.Table.from_pandas(_frame(), preserve_index=False), p, row_group_size=300)
    assert pq.ParquetFile(p).metadata.num_row_groups == 7
    table = parquet_reader.read_parquet_table(p, str(p))
    assert isinstance(table, NumericTable)
    assert [c.dtype for c in table.columns] == [np.float64] * 3 + [np.int64]
    fast = read_dataset(p)
    monkeypatch.setattr(parquet_reader, "_plain_numbers", lambda pf: False)
    assert not isinstance(parquet_reader.read_parquet_table(p, str(p)), NumericTable)
    _same(fast, read_dataset(p))


@pytest.mark.parametrize("kind", ["null", "datetime", "text", "index", "float32"])
def test_other_files_are_read_by_pandas(tmp_path: Path, kind: str) -> None:
    f = _frame(400)
    index = False
    if kind == "null":
        f.loc[5, "position"] = np.nan
    elif kind == "datetime":
        f["stamp"] = pd.Timestamp("2026-01-01") + pd.to_timedelta(f["time_s"], unit="s")
    elif kind == "text":
        f["note"] = "ok"
    elif kind == "index":
        f.index = pd.Index(np.arange(400) * 2, name="k")
        index = True
    else:
        f["position"] = f["position"].astype(np.float32)
    p = tmp_path / f"{kind}.parquet"
    f.to_parquet(p, index=index)
    table = parquet_reader.read_parquet_table(p, str(p))
    assert not isinstance(table, NumericTable)
    assert list(table.names) == [str(c) for c in f.columns]
