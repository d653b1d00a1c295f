"""Min/max decimation: known answers and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch._errors import ParameterError
from valvewatch.web import minmax_decimate


def test_known_columns():
    t = np.arange(10.0)
    x = np.array([3, 1, 4, 1, 5, 9, 2, 6, 5, 3], dtype=float)
    d = minmax_decimate(t, {"x": x}, 0.0, 10.0, 2)
    assert d.count.tolist() == [5, 5]
    assert d.lo["x"].tolist() == [1.0, 2.0] and d.hi["x"].tolist() == [5.0, 9.0]
    assert d.t.tolist() == [2.0, 7.0]


def test_few_points_are_kept_whole_and_the_span_cuts():
    d = minmax_decimate([1.0, 2.0, 3.0, 9.0], {"x": [1.0, 2.0, 3.0, 4.0]}, 1.5, 5.0, 100)
    assert d.t.tolist() == [2.0, 3.0] and d.lo["x"].tolist() == d.hi["x"].tolist() == [2.0, 3.0]


def test_a_single_spike_survives_a_year():
    n = 197_100
    t = np.arange(n) * 160.0
    x = np.zeros(n)
    x[123_457] = 7.0
    d = minmax_decimate(t, {"x": x}, 0.0, n * 160.0, 1000)
    assert d.t.size == 1000 and d.hi["x"].max() == 7.0 and d.count.sum() == n


def test_bad_arguments():
    with pytest.raises(ParameterError, match="points"):
        minmax_decimate([0.0], {}, 0.0, 1.0, 0)
    with pytest.raises(ParameterError, match="stop"):
        minmax_decimate([0.0], {}, 1.0, 1.0, 10)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=400),
    st.integers(1, 50),
)
def test_envelope_properties(values, points):
    x = np.array(values)
    t = np.arange(x.size, dtype=float)
    d = minmax_decimate(t, {"x": x}, 0.0, float(x.size), points)
    assert d.count.sum() == x.size and d.t.size <= max(points, x.size)
    assert np.all(d.lo["x"] <= d.hi["x"])
    assert d.lo["x"].min() == x.min() and d.hi["x"].max() == x.max()
    assert np.all(np.diff(d.t) > 0)
