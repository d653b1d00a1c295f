"""A record whose clock leaps (stamps a year ahead, then back) is split, never filled.

The samples are taken in the order of their stamps: the leaped ones stand apart as a
segment of their own, the record before and after the leap joins where its stamps do,
and the record holds exactly its rows (nothing is put on a grid over the year). A
smaller step back (a daylight-saving repeat, stamps out of order) stays an error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from valvewatch._errors import DataError
from valvewatch.data import ReadOptions, read_dataset
from valvewatch.fleet import ValveRow
from valvewatch.pipeline import TrainingSettings, read_valve_record

YEAR = 365 * 86400.0


def _write(path: Path, t: np.ndarray) -> Path:
    u = 20 + 80 * np.random.default_rng(0).random(t.size)
    y = (u - 20) / 80
    rows = "".join(f"{a:.10g},{b:.10g},{c:.10g}\n" for a, b, c in zip(t, u, y, strict=True))
    path.write_text("time_s,pressure_kpa,position\n" + rows)
    return path


@pytest.mark.parametrize("leaped", [1, 5])
def test_a_year_ahead_and_back_is_split_and_not_filled(tmp_path: Path, leaped: int) -> None:
    t = np.r_[np.arange(300.0), YEAR + np.arange(leaped), 300 + np.arange(300.0)]
    ds = read_dataset(_write(tmp_path / "r.csv", t), ReadOptions())
    assert ds.n_samples == t.size  # every row, no sample filled in
    assert ds.segments == ((0, 600), (600, 600 + leaped))
    assert ds.time_s is not None and np.all(np.diff(ds.time_s) > 0)
    np.testing.assert_array_equal(ds.time_s[:600], np.arange(600.0))


def test_a_fleet_record_whose_stamps_leap_is_split(tmp_path: Path) -> None:
    t = np.r_[np.arange(400.0), YEAR, 400 + np.arange(400.0)]
    row = ValveRow("V1", (str(_write(tmp_path / "r.csv", t)),), ReadOptions(), TrainingSettings())
    rec = read_valve_record(row.files, row.read, valve=row.valve)
    assert rec.data.n_samples == 801 and rec.data.segments == ((0, 800), (800, 801))
    assert rec.time_s[-1] == YEAR


@pytest.mark.parametrize("back_s", [3600.0, 2.0])
def test_a_smaller_step_back_is_still_an_error(tmp_path: Path, back_s: float) -> None:
    t = np.r_[np.arange(5000.0), 5000 - back_s + np.arange(100.0)]
    with pytest.raises(DataError, match="goes backwards"):
        read_dataset(_write(tmp_path / "r.csv", t), ReadOptions())


@pytest.mark.parametrize("far", [1e19, 1e300])
def test_a_stamp_too_far_to_count_in_steps_is_refused_without_a_cast_warning(
    tmp_path: Path, far: float
) -> None:
    import warnings

    t = np.r_[np.arange(300.0), far]
    path = _write(tmp_path / "far.csv", t)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "invalid value encountered in cast" was one
        with pytest.raises(DataError) as exc:
            read_dataset(path, ReadOptions(dt=1.0))
    text = str(exc.value)
    assert text.startswith(f"{path}: a time stamp lies {far:.3g} s after the first")
    assert "2**53" in text and "\n" not in text
