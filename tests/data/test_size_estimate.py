"""A table's size is estimated before it is parsed: a file too long for a record, or one whose
tail holds no line breaks (a sparse file padded with zero bytes), is refused in one line
without being read to its end.

The limits are patched down so that small files reach them; the sparse files take no disk
space (``truncate`` leaves a hole).
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
import pytest

from valvewatch import _limits
from valvewatch._errors import DataError
from valvewatch.cli import main
from valvewatch.data import _size, _text, read_dataset


def _record(path, n: int) -> None:
    g = np.random.default_rng(0)
    t = np.arange(n) * 0.1
    pd.DataFrame(
        {"time_s": t, "pressure_kpa": 20 + 80 * g.random(n), "position": g.random(n)}
    ).to_csv(path, index=False)


@pytest.fixture
def no_parsing(monkeypatch):
    """Fail the test if the table is parsed (the refusal must come first)."""

    def parse(*_a, **_k):
        raise AssertionError("the file was parsed")

    monkeypatch.setattr(_text, "_parse_frame", parse)
    monkeypatch.setattr(_text, "plain_columns", parse)
    monkeypatch.setattr(pd, "read_parquet", parse)  # the Parquet reader imports pandas late


@pytest.mark.parametrize("n", [200, 3000, 20000])
def test_the_estimate_is_close_to_the_row_count(tmp_path, n):
    path = tmp_path / "r.csv"
    _record(path, n)
    head = path.read_bytes()[: _text.SNIFF_BYTES]
    rows, per_row, empty_at = _size.estimate_rows(path, head)
    assert empty_at == -1
    assert abs(rows - (n + 1)) <= 0.02 * (n + 1)  # n rows and the header line
    assert per_row == pytest.approx(os.path.getsize(path) / (n + 1), rel=0.02)


def test_a_file_of_too_many_rows_is_refused_before_parsing(tmp_path, monkeypatch, no_parsing):
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 5000)
    path = tmp_path / "long.csv"
    _record(path, 20000)
    with pytest.raises(DataError) as exc:
        read_dataset(path)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: ")
    assert "about 2" in msg and "rows, more than the 5,000 samples a record may hold" in msg
    assert "MAX_SAMPLES" in msg and "split the file" in msg


def test_near_the_limit_the_exact_count_decides(tmp_path, monkeypatch):
    # within the estimate's margin the file is parsed and its samples counted exactly
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 2950)
    path = tmp_path / "r.csv"
    _record(path, 3000)
    with pytest.raises(DataError, match="3,000 samples are more than the 2,950"):
        read_dataset(path)
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 3000)
    assert read_dataset(path).u.size == 3000


def test_a_sparse_tail_of_zero_bytes_is_refused_without_reading_it(tmp_path, no_parsing):
    path = tmp_path / "sparse.csv"
    _record(path, 3000)
    os.truncate(path, 2 << 30)  # 2 GiB, a hole after the first 90 kB
    with pytest.raises(DataError) as exc:
        read_dataset(path)
    msg = str(exc.value)
    assert "only zero bytes for more than 1,048,576 bytes" in msg and "sparse" in msg
    assert f"of {2 << 30:,}" in msg


def test_a_tail_without_line_breaks_is_refused(tmp_path, monkeypatch, no_parsing):
    monkeypatch.setattr(_limits, "MAX_LINE_BYTES", 10000)
    path = tmp_path / "tail.csv"
    _record(path, 3000)
    with open(path, "ab") as fh:
        fh.write(b"1" * 200_000)  # one endless number, not zero bytes
    with pytest.raises(DataError, match="no line break for more than 10,000 bytes"):
        read_dataset(path)


def test_a_short_last_line_is_not_a_padded_tail(tmp_path, monkeypatch):
    # a sampled block without a line break is only refused when the stretch is long
    monkeypatch.setattr(_size, "BLOCK_BYTES", 64)
    path = tmp_path / "r.csv"
    _record(path, 3000)
    with open(path, "ab") as fh:
        # the last row, longer than a sampled block, without its line break
        fh.write(b"300.0,50." + b"0" * 100 + b",0.5")
    head = path.read_bytes()[: _text.SNIFF_BYTES]
    assert _size.estimate_rows(path, head)[2] > 0  # the last block holds no line break
    assert read_dataset(path).u.size == 3001


def test_a_parquet_file_of_too_many_rows_is_refused_from_its_footer(
    tmp_path, monkeypatch, no_parsing
):
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 1000)
    path = tmp_path / "long.parquet"
    pd.DataFrame(
        {"time_s": np.arange(1001) * 0.1, "pressure_kpa": 50.0, "position": 0.5}
    ).to_parquet(path)
    with pytest.raises(DataError, match="holds 1,001 rows, more than the 1,000 samples"):
        read_dataset(path)


def test_the_cli_says_it_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 1000)
    path = tmp_path / "long.csv"
    _record(path, 5000)
    assert main(["inspect", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1 and err[0].startswith("valvewatch inspect: error: ") and str(path) in err[0]
    )
    assert "rows, more than the 1,000 samples" in err[0]
