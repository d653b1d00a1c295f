"""Fixtures shared by every test folder: the real data records beside the project, and the
Hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
DAMADICS = SHARED / "damadics-lublin-onehour"
STICTION = SHARED / "stictiongpt-plant"


@pytest.fixture(scope="session")
def small_model():
    """The suite's one small paper-valve predictor, trained once for every test folder that
    needs a model and not a particular one: 1500 samples of the paper's valve (seed 0), a
    two-sigmoid network, and a common threshold of 0.05 (a rule that needs no
    calibration)."""
    from valvewatch.detection import CommonThreshold
    from valvewatch.excitation import band_limited_uniform
    from valvewatch.model import NarxPredictor
    from valvewatch.valve import simulate

    g = np.random.default_rng(0)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)
    return m, CommonThreshold(0.05)


@pytest.fixture(scope="session")
def small_model_file(tmp_path_factory, small_model) -> Path:
    """:func:`small_model` as a model file with its rule (160-sample windows at 0.1 s)."""
    from valvewatch.detection import detector_config
    from valvewatch.model import ValveModel

    m, rule = small_model
    path = tmp_path_factory.mktemp("small-model") / "v.json"
    ValveModel(m, detector=detector_config(rule, window=160, dt=0.1)).save(path)
    return path


@pytest.fixture(scope="session", autouse=True)
def _one_damadics_detector_per_setting():
    """The DAMADICS detector trained once per setting for the whole suite.

    The benchmark, its traces, its isolation and the CLI each train the detector from
    their arguments (``_benchmark._trained``); within one test run the same arguments give
    the same detector, so the training is kept, keyed by everything it depends on (the
    actuator, the false-alarm rate, window, hold and the seed sequence's entropy and
    spawn key). Tests that train a detector themselves (``train_damadics_detector``
    called directly) still train their own.
    """
    from valvewatch.evaluation.damadics import _benchmark

    train = _benchmark.train_damadics_detector
    kept: dict[tuple, object] = {}

    def once(actuator, *, false_alarm_rate, window, hold, rng):
        key = (actuator, false_alarm_rate, window, hold, rng.entropy, tuple(rng.spawn_key))
        if key not in kept:
            kept[key] = train(
                actuator, false_alarm_rate=false_alarm_rate, window=window, hold=hold, rng=rng
            )
        return kept[key]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_benchmark, "train_damadics_detector", once)
        yield


@pytest.fixture(scope="session")
def damadics() -> Path:
    if not (DAMADICS / "OneHourTestData_ExampleII.mat").is_file():
        pytest.skip(
            "the DAMADICS one-hour record is not redistributed; put it in "
            "../shared/data/damadics-lublin-onehour to run this test"
        )
    return DAMADICS


@pytest.fixture(scope="session")
def stiction() -> Path:
    if not (STICTION / "stiction_data").is_dir():
        pytest.skip("the StictionGPT plant exports are not in ../shared/data/stictiongpt-plant")
    return STICTION


# Hypothesis: derandomised and without an example database in CI (CI=true), so a run is a
# pure function of the code; locally the default random search keeps looking for new cases.
# Select a profile explicitly with ``pytest --hypothesis-profile=ci``.
settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
