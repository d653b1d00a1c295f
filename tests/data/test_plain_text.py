"""A table of plain numbers is read without pandas into exactly what pandas would give."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from valvewatch.data import _text, read_dataset, read_raw_table
from valvewatch.data._plain_text import plain_columns
from valvewatch.data._table import NumericTable


def _formats(draw, n: int, kind: str) -> list[str]:
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    if kind == "int":
        return [str(int(v)) for v in rng.integers(-(10**6), 10**6, n)]
    if kind == "signed":
        return [f"{int(v):+d}" for v in rng.integers(-99, 99, n)]
    values = rng.uniform(-1e3, 1e3, n) * 10.0 ** rng.integers(-8, 8, n)
    fmt = {"g10": "%.10g", "g17": "%.17g", "f3": "%.3f", "e": "%.6e"}[kind]
    return [fmt % v for v in values]


@st.composite
def plain_tables(draw):
    n = draw(st.integers(1, 60))
    k = draw(st.integers(2, 5))
    delimiter = draw(st.sampled_from([",", ";", "\t"]))
    kinds = draw(
        st.lists(
            st.sampled_from(["int", "signed", "g10", "g17", "f3", "e"]), min_size=k, max_size=k
        )
    )
    names = ["time_s", "pressure_kpa", "position", "x", "y"][:k]
    columns = [_formats(draw, n, kind) for kind in kinds]
    lines = [delimiter.join(names)] + [delimiter.join(row) for row in zip(*columns, strict=True)]
    end = draw(st.sampled_from(["\n", ""]))
    return "\n".join(lines) + end


def _both(tmp_path, text: str, monkeypatch) -> tuple:
    f = tmp_path / "t.csv"
    f.write_text(text, encoding="ascii")
    fast = read_raw_table(f)
    with monkeypatch.context() as m:
        m.setattr(_text, "plain_columns", lambda *a, **k: None)
        slow = read_raw_table(f)
    return f, fast, slow


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(text=plain_tables())
def test_plain_tables_give_pandas_cells(tmp_path, monkeypatch, text):
    _, fast, slow = _both(tmp_path, text, monkeypatch)
    assert isinstance(fast, NumericTable) and not isinstance(slow, NumericTable)
    pd.testing.assert_frame_equal(fast.frame, slow.frame)  # dtypes (int64 / float64) too
    for f in dataclasses.fields(slow):
        if f.name != "frame":
            assert getattr(fast, f.name) == getattr(slow, f.name), f.name
    assert fast.n_rows == slow.n_rows
    assert np.array_equal(fast.row_ids(), slow.row_ids())


def _same_dataset(a, b) -> None:
    assert np.array_equal(a.u, b.u) and np.array_equal(a.y, b.y)
    assert np.array_equal(a.time_s, b.time_s) and a.dt == b.dt and a.segments == b.segments
    assert a.extra.keys() == b.extra.keys()
    for key in a.extra:
        assert a.extra[key].dtype == b.extra[key].dtype, key
        assert np.array_equal(a.extra[key], b.extra[key]), key
    assert a.report == b.report


@pytest.mark.parametrize("stamps", ["regular", "irregular", "integer"])
def test_a_plain_record_reads_as_through_pandas(tmp_path, monkeypatch, stamps):
    rng = np.random.default_rng(1)
    n = 400
    t = np.arange(n) * 0.1
    if stamps == "irregular":  # resampled: the pandas path does that part
        t = np.sort(t + rng.uniform(0, 0.03, n))
    time = [str(int(v)) for v in range(n)] if stamps == "integer" else [f"{v:.10g}" for v in t]
    p = rng.uniform(20, 100, n)
    x = rng.uniform(0, 1, n)
    text = "time_s,pressure_kpa,position\n" + "".join(
        f"{a},{b:.10g},{c:.10g}\n" for a, b, c in zip(time, p, x, strict=True)
    )
    f, _, _ = _both(tmp_path, text, monkeypatch)
    fast = read_dataset(f)
    with monkeypatch.context() as m:
        m.setattr(_text, "plain_columns", lambda *a, **k: None)
        slow = read_dataset(f)
    _same_dataset(fast, slow)
    assert fast.report.resampled == (stamps == "irregular")
    if stamps != "irregular":
        assert np.allclose(fast.u, (p - 20) / 80, rtol=1e-9)


@pytest.mark.parametrize(
    "body",
    [
        '"0",50,0.5\n1,50,0.5\n',  # quotes
        "0,50,0.5\n\n1,50,0.5\n",  # a blank line
        "0,,0.5\n1,50,0.5\n",  # a missing cell
        "0,NaN,0.5\n1,50,0.5\n",  # a missing-value text
        "0, 50,0.5\n1,50,0.5\n",  # a space
        "0,50,0.5\r\n1,50,0.5\r\n",  # CRLF line ends
        "0,50,0.5\n1,50\n",  # a short line
        "0,50,0.5,9\n1,50,0.5,9\n",  # more fields than the header
        "0,1e999,0.5\n1,50,0.5\n",  # not finite
        "0,5-0,0.5\n1,50,0.5\n",  # not a number
        "0,50,0.5\n1,50,0.5\n2,50,0.5\xb0\n",  # not ASCII
    ],
)
def test_anything_else_is_left_to_pandas(tmp_path, body):
    f = tmp_path / "t.csv"
    f.write_text("time_s,pressure_kpa,position\n" + body, encoding="latin-1", newline="")
    assert (
        plain_columns(f, delimiter=",", decimal=".", data_line=1, n_fields=3, encoding="utf-8")
        is None
    )


def test_a_missing_cell_is_still_counted(tmp_path):
    f = tmp_path / "t.csv"
    rows = "".join(f"{k},{50 + k % 7},{0.5}\n" for k in range(30))
    f.write_text("time_s,pressure_kpa,position\n" + rows.replace("\n3,53", "\n3,", 1))
    ds = read_dataset(f)
    assert ds.report.missing["pressure_kpa"] == 1
    assert not isinstance(read_raw_table(f), NumericTable)
