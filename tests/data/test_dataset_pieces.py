"""Holding out validation and cutting a record into the pieces a fit learns from."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError
from valvewatch.data import Dataset


def _record(n: int, segments: tuple[tuple[int, int], ...]) -> Dataset:
    u = np.linspace(0.0, 1.0, n)
    return Dataset(
        u=u, y=u[::-1].copy(), dt=0.1, time_s=np.arange(n) * 0.1, segments=segments, source="r"
    )


def test_hold_out_keeps_the_segments_of_each_part() -> None:
    ds = _record(100, ((0, 40), (50, 100)))
    train, val = ds.hold_out(0.25, 3)
    assert (train.n_samples, val.n_samples) == (75, 25)
    assert train.segments == ((0, 40), (50, 75)) and val.segments == ((0, 25),)
    np.testing.assert_array_equal(val.u, ds.u[75:])


def test_hold_out_refuses_a_part_without_a_segment() -> None:
    ds = _record(100, ((0, 80), (98, 100)))  # the tail holds only a 2-sample piece
    with pytest.raises(DataError, match="r: 100 samples are too few to hold out 10 %"):
        ds.hold_out(0.1, 3)


def test_pieces_drop_short_segments_and_refuse_when_none_is_left() -> None:
    ds = _record(20, ((0, 2), (5, 20)))
    us, ys = ds.pieces(3)
    assert len(us) == 1 and us[0].size == 15
    np.testing.assert_array_equal(ys[0], ds.y[5:20])
    with pytest.raises(DataError, match="no contiguous segment has the 16 samples"):
        ds.pieces(16)


def test_signals_only_drops_the_file_columns_and_owns_its_time_axis(tmp_path) -> None:
    """A Parquet record's time axis and other columns are the file's columns (or views
    into its table); without them (signals_only) nothing of the record keeps them alive."""
    import pandas as pd

    from valvewatch.data import read_dataset, release_reader_memory

    n = 500
    t = np.arange(n) * 0.1
    frame = pd.DataFrame({"time_s": t, "pressure_kpa": 60.0 + 30.0 * np.sin(t),
                          "position": 0.5 + 0.3 * np.sin(t - 0.2)})  # fmt: skip
    frame.to_parquet(tmp_path / "r.parquet")
    ds = read_dataset(tmp_path / "r.parquet")
    assert ds.extra and ds.time_s is not None
    assert any(np.shares_memory(ds.time_s, v) for v in ds.extra.values())
    lean = ds.signals_only()
    release_reader_memory()
    assert lean.extra == {} and lean.time_s is not None and lean.time_s.base is None
    np.testing.assert_array_equal(lean.time_s, ds.time_s)
    assert lean.u is ds.u and lean.y is ds.y and lean.segments == ds.segments
    assert lean.report is ds.report
