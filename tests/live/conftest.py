"""A small trained model with a calibrated rule, shared by the monitor's tests."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.detection import CommonThreshold, detector_config
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor, ValveModel
from valvewatch.valve import simulate


@pytest.fixture(scope="session")
def small_model():
    g = np.random.default_rng(0)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)
    rule = CommonThreshold(0.05)
    return m, rule


@pytest.fixture
def model_file(tmp_path, small_model):
    path = tmp_path / "v.json"
    m, rule = small_model
    ValveModel(m, detector=detector_config(rule, window=160, dt=0.1)).save(path)
    return path
