"""Several recordings of a valve joined end to end (:func:`valvewatch.data.join_records`)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError, ParameterError
from valvewatch.data import Dataset, join_records


def _rec(n: int, start: float, *, dt: float = 0.1, **kw) -> Dataset:
    u = np.linspace(0.0, 1.0, n)
    return Dataset(u=u, y=u**2, dt=dt, time_s=start + dt * np.arange(n), **kw)


def test_each_records_segments_stay_their_own_with_their_samples() -> None:
    a = _rec(10, 0.0, segments=((0, 4), (4, 10)), source="a.csv", extra={"P1": np.ones(10)})
    b = _rec(5, 100.0, source="b.csv", extra={"P1": np.zeros(5), "P2": np.ones(5)})
    j = join_records([a, b])
    assert j.segments == ((0, 4), (4, 10), (10, 15))
    np.testing.assert_array_equal(j.u, np.concatenate([a.u, b.u]))
    np.testing.assert_array_equal(j.y, np.concatenate([a.y, b.y]))
    np.testing.assert_array_equal(j.time_s, np.concatenate([a.time_s, b.time_s]))
    assert set(j.extra) == {"P1"} and j.extra["P1"].tolist() == [1.0] * 10 + [0.0] * 5
    assert j.source == "a.csv, b.csv" and j.dt == 0.1
    assert join_records([a]) is a


def test_records_of_other_sample_times_or_without_output_are_refused() -> None:
    a, b = _rec(10, 0.0, source="a.csv"), _rec(10, 0.0, dt=0.2, source="b.csv")
    with pytest.raises(ParameterError, match=r"^b\.csv: sample time 0\.2 s differs from 0\.1 s"):
        join_records([a, b])
    no_y = Dataset(u=np.zeros(5), y=None, dt=0.1)
    with pytest.raises(DataError):
        join_records([a, no_y])
