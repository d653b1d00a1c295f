"""One input signal, however it is shaped: (n,) and (n, 1) are the same; more columns refused."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import simulate


@pytest.fixture(scope="module")
def record() -> tuple[np.ndarray, np.ndarray]:
    u = band_limited_uniform(900, rng=3)
    return u, simulate(u, noise_std=0.002, rng=4)


def _model() -> NarxPredictor:
    return NarxPredictor(n_sigmoids=2, n_starts=1, max_iter=10, rng=0)


def test_fit_on_a_column_equals_fit_on_the_signal(record: tuple[np.ndarray, np.ndarray]) -> None:
    u, y = record
    a = _model().fit(u, y)
    b = _model().fit(u[:, None], y[:, None])
    np.testing.assert_array_equal(a.theta_, b.theta_)
    c = _model().fit(u[:, None], y)
    np.testing.assert_array_equal(a.theta_, c.theta_)


def test_predict_on_a_column_gives_the_signal(record: tuple[np.ndarray, np.ndarray]) -> None:
    u, y = record
    m = _model().fit(u, y)
    flat = m.predict(u)
    col = m.predict(u[:, None])
    assert col.shape == flat.shape == (u.size,)
    np.testing.assert_array_equal(col, flat)
    np.testing.assert_array_equal(
        m.predict(u[:, None], y[:, None], mode="one-step"), m.predict(u, y, mode="one-step")
    )
    batch = m.predict(np.vstack([u, u]))  # rows are still records
    assert batch.shape == (2, u.size)
    np.testing.assert_array_equal(batch[1], flat)


@pytest.mark.parametrize("k", [2, 3, 16])
def test_several_input_columns_are_refused_by_name(
    record: tuple[np.ndarray, np.ndarray], k: int
) -> None:
    u, y = record
    with pytest.raises(ParameterError, match=rf"'u' parameter .* Got shape \({u.size}, {k}\)"):
        _model().fit(np.tile(u[:, None], (1, k)), y)
    with pytest.raises(ParameterError, match="'y_val' parameter"):
        _model().fit(u, y, u[:300], np.tile(y[:300, None], (1, k)))
