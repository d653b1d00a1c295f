"""The one definition of NRMSE and fit %: known answers and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from valvewatch import evaluation
from valvewatch.metrics import fit_percent, nrmse, predicted


def test_known_answers() -> None:
    y = np.array([0.0, 1.0, 0.0, 1.0])  # std 0.5
    assert nrmse(y, y) == 0.0
    assert fit_percent(y, y) == 100.0
    assert nrmse(y, y + 0.25) == pytest.approx(0.5)
    assert fit_percent(y, y + 0.25) == pytest.approx(50.0)
    assert nrmse(y, np.full(4, 0.5)) == pytest.approx(1.0)  # predicting the mean
    assert fit_percent(y, np.full(4, 0.5)) == pytest.approx(0.0)
    assert fit_percent(y, 1.0 - y) == pytest.approx(-100.0)


def test_constant_record_gives_the_rms_error() -> None:
    assert nrmse(np.ones(5), np.full(5, 1.5)) == pytest.approx(0.5)


def test_fit_percent_of_several_records_centres_each_on_its_own_mean() -> None:
    y = np.array([[0.0, 1.0], [10.0, 11.0]])
    yhat = y + np.array([[0.5, 0.5], [0.0, 0.0]])
    # ||e|| = sqrt(0.5); ||y - row means|| = 1
    assert fit_percent(y, yhat) == pytest.approx(100 * (1 - np.sqrt(0.5)))


def test_predicted_drops_the_initial_state() -> None:
    x = np.arange(12.0).reshape(2, 6)
    np.testing.assert_array_equal(predicted(x, 2), x[:, 2:])
    np.testing.assert_array_equal(predicted(x[0], 0), x[0])


def test_evaluation_re_exports_the_same_functions() -> None:
    assert evaluation.nrmse is nrmse and evaluation.fit_percent is fit_percent


@given(
    arrays(np.float64, 20, elements=st.floats(-10, 10)),
    arrays(np.float64, 20, elements=st.floats(-1, 1)),
)
def test_fit_is_one_hundred_times_one_minus_nrmse(y: np.ndarray, e: np.ndarray) -> None:
    assume(np.std(y) > 1e-3)
    assert fit_percent(y, y + e) == pytest.approx(100 * (1 - nrmse(y, y + e)), abs=1e-9)
    assert nrmse(y, y + e) >= 0.0
