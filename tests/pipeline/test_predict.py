"""A record's prediction segment by segment (:func:`valvewatch.pipeline.predict_record`)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError
from valvewatch.data import Dataset
from valvewatch.excitation import band_limited_uniform
from valvewatch.metrics import fit_percent
from valvewatch.model import ValveModel
from valvewatch.pipeline import predict_record
from valvewatch.valve import simulate


@pytest.fixture(scope="module")
def record() -> Dataset:
    """600 samples of the paper's valve in two segments, and a third of 2 samples."""
    g = np.random.default_rng(3)
    u = band_limited_uniform(602, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    return Dataset(u=u, y=y, dt=0.1, segments=((0, 300), (300, 600), (600, 602)), source="r")


def test_each_segment_is_predicted_on_its_own_and_the_short_one_not(small_model, record):
    m, _ = small_model
    res = predict_record(ValveModel(m), record)
    lag = m.max_lag_
    assert res.lag == lag and res.predicted_segments == 2
    for a, b in ((0, 300), (300, 600)):
        np.testing.assert_allclose(res.predicted[a:b], m.predict(record.u[a:b], record.y[a:b]))
        assert not res.scored[a : a + lag].any() and res.scored[a + lag : b].all()
    assert np.isnan(res.predicted[600:]).all() and not res.scored[600:].any()
    expected = fit_percent(record.y[res.scored], res.predicted[res.scored])
    assert res.fit_pct == pytest.approx(expected) and res.fit_pct > 90


def test_one_step_uses_the_measured_past_and_no_output_gives_no_fit(small_model, record):
    m, _ = small_model
    one = predict_record(ValveModel(m), record, mode="one-step")
    want = m.predict(record.u[300:600], record.y[300:600], mode="one-step")
    np.testing.assert_allclose(one.predicted[300:600], want)
    assert not np.allclose(want, predict_record(ValveModel(m), record).predicted[300:600])
    no_y = Dataset(u=record.u, y=None, dt=0.1, segments=record.segments)
    assert predict_record(ValveModel(m), no_y).fit_pct is None


def test_a_record_of_short_segments_only_is_refused(small_model) -> None:
    m, _ = small_model
    rec = Dataset(u=np.zeros(4), y=np.zeros(4), dt=0.1, segments=((0, 2), (2, 4)))
    with pytest.raises(DataError, match=r"^r\.csv: no segment is longer than the 2 samples"):
        predict_record(ValveModel(m), rec, name="r.csv")
