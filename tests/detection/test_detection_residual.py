"""Residual of a free-run predictor; a perfect predictor gives zero residual energy."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError, ParameterError
from valvewatch.detection import (
    OneClassThreshold,
    detect,
    free_run,
    residual,
    start_samples,
    windowed_energies,
)
from valvewatch.evaluation import PhysicalPredictor
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate


def test_a_perfect_predictor_gives_zero_residual_energy():
    u = band_limited_uniform(1000, rng=3)
    y = simulate(u)
    r, yhat = residual(PhysicalPredictor(), u, y)
    assert np.all(r == 0.0)
    np.testing.assert_array_equal(yhat, y)
    for restart in ("segment", "window"):
        e, _ = windowed_energies(PhysicalPredictor(), u, y, step=40, restart=restart)
        assert len(e) == (1000 - 160) // 40 + 1
        assert np.all(e.residual == 0.0)
        assert np.all(e.input > 0)


def test_a_batch_of_records_is_started_from_each_first_output():
    u = np.stack([band_limited_uniform(200, rng=s) for s in range(3)])
    y = simulate(u, y0=np.array([0.1, 0.5, 0.9]))
    np.testing.assert_array_equal(free_run(PhysicalPredictor(), u, y), y)


def test_the_residual_shows_a_fault():
    u = band_limited_uniform(800, rng=4)
    y = simulate(u, faults=[FaultSpec("pressure_offset", -5.0)])
    r, _ = residual(PhysicalPredictor(), u, y)
    assert np.sqrt(np.mean(r**2)) > 0.02


def test_segments_are_processed_separately_and_windows_do_not_cross_them():
    u = band_limited_uniform(1000, rng=5)
    y = simulate(u)
    y[500:] = simulate(u[500:], y0=0.9)  # a jump at 500: two separate records
    segs = [(0, 500), (500, 1000)]
    e, yhat = windowed_energies(PhysicalPredictor(), u, y, segments=segs)
    assert e.start.tolist() == [0, 160, 320, 500, 660, 820]
    assert np.all(e.residual == 0.0)
    assert np.isnan(yhat).sum() == 0
    # processed as one record, the predictor misses the jump
    e_one, _ = windowed_energies(PhysicalPredictor(), u, y)
    assert e_one.residual.max() > 0


def test_detect_flags_the_faulty_half_of_a_record():
    u = band_limited_uniform(1600, rng=6)
    y = simulate(u, faults=[FaultSpec("friction", 0.10, start_sample=800)], noise_std=0.002, rng=1)
    healthy = simulate(band_limited_uniform(20000, rng=7), noise_std=0.002, rng=2)
    pp = PhysicalPredictor()
    cal, _ = windowed_energies(pp, band_limited_uniform(20000, rng=7), healthy, step=40)
    rule = OneClassThreshold(0.01).fit(cal)
    res = detect(pp, u, y, rule)
    assert res.n_windows == 10
    assert not res.faulty[:5].any()
    assert res.faulty[5:].all()
    s = res.summary()
    assert s["windows"] == 10 and s["faulty"] == 5 and s["first_faulty_start"] == 800
    w = res.windows()[0]
    assert set(w) == {
        "start",
        "end",
        "energy_input",
        "energy_output",
        "energy_residual",
        "residual_rms_pct",
        "score",
        "faulty",
    }


def test_start_samples_and_bad_predictors():
    class Two:
        na = 2

        def predict(self, u, y_init=None, mode="free-run"):
            return np.zeros((3,))

    assert start_samples(PhysicalPredictor()) == 1
    assert start_samples(Two()) == 2
    with pytest.raises(ParameterError, match="returned shape"):
        free_run(Two(), np.zeros(10), np.zeros(10))
    with pytest.raises(DataError, match="too short"):
        free_run(Two(), np.zeros(2), np.zeros(2))
    with pytest.raises(ParameterError, match="shape of 'u'"):
        residual(PhysicalPredictor(), np.zeros(10), np.zeros(9))


def test_physical_predictor_with_other_parameters_is_imperfect():
    u = band_limited_uniform(500, rng=8)
    y = simulate(u)
    r, _ = residual(PhysicalPredictor(ValveParams(friction=0.04)), u, y)
    assert 0 < np.abs(r).max() < 0.05
