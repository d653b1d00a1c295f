"""NarxPredictor: fit, predict, file round trip, known answers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch import ModelFileError, NotFittedError, ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.metrics import nrmse, predicted
from valvewatch.model import NarxPredictor, ValveModel, load_model
from valvewatch.valve import simulate


def _valve(seed: int, n: int = 1500, noise: float = 0.002) -> tuple[np.ndarray, np.ndarray]:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    # start mid-stroke: a record that starts beyond the positions seen in training
    # measures extrapolation, not the fit
    return u, simulate(u, y0=0.5, noise_std=noise, rng=g)


@pytest.fixture(scope="module")
def valve_model() -> NarxPredictor:
    u, y = _valve(1)
    uv, yv = _valve(2)
    return NarxPredictor(sigmoid_grid=(0, 4, 8), n_starts=2, rng=0).fit(u, y, uv, yv)


def _nrmse(y: np.ndarray, yhat: np.ndarray) -> float:
    """Free-run NRMSE over the predicted samples (the first is the initial state)."""
    return nrmse(predicted(y, 1), predicted(yhat, 1))


def test_valve_free_run_is_accurate_and_linear_dominates(valve_model: NarxPredictor) -> None:
    ut, yt = _valve(3)
    yhat = valve_model.predict(ut, y_init=yt[0])
    assert _nrmse(yt, yhat) < 0.03
    assert valve_model.analysis_ is not None
    assert valve_model.analysis_.rows[0].family == "linear"
    assert "linear" in valve_model.analysis_.dominant
    assert valve_model.n_sigmoids_ in (0, 4, 8)
    assert [p[0] for p in valve_model.cv_curve_] == [0, 4, 8]
    # a nonlinear model beats the linear one on this valve
    assert valve_model.cv_curve_[-1][2] < 0.5 * valve_model.cv_curve_[0][2]


def test_batch_free_run_equals_row_by_row(valve_model: NarxPredictor) -> None:
    ut, yt = _valve(4, n=640)
    u = ut.reshape(4, 160)
    y0 = yt.reshape(4, 160)[:, :1]
    batch = valve_model.predict(u, y_init=y0)
    rows = np.vstack([valve_model.predict(u[i], y_init=y0[i]) for i in range(4)])
    np.testing.assert_array_equal(batch, rows)
    assert batch.shape == (4, 160)
    np.testing.assert_array_equal(batch[:, 0], y0[:, 0])


def test_default_initial_state_is_first_input(valve_model: NarxPredictor) -> None:
    u = np.full(50, 0.6)
    yhat = valve_model.predict(u)
    assert yhat[0] == 0.6
    # held input at the start of the record: the model stays near rest
    assert np.max(np.abs(yhat - 0.6)) < 0.05


def test_one_step_uses_measured_output(valve_model: NarxPredictor) -> None:
    ut, yt = _valve(5, n=400)
    one = valve_model.predict(ut, yt, mode="one-step")
    assert one[0] == yt[0]
    # one step ahead = a two-sample free run started from the measured y[k-1]
    windows = np.lib.stride_tricks.sliding_window_view(ut, 2)
    two = valve_model.predict(windows, y_init=yt[:-1])
    np.testing.assert_allclose(one[1:], two[:, 1], rtol=0, atol=1e-15)
    with pytest.raises(ParameterError, match="one-step"):
        valve_model.predict(ut, mode="one-step")


def test_save_load_gives_identical_predictions(valve_model: NarxPredictor, tmp_path) -> None:
    path = tmp_path / "m.json"
    ValveModel(valve_model, detector={"threshold": 0.123, "window": 160}).save(path)
    m2 = load_model(path)
    ut, _ = _valve(6, n=500)
    np.testing.assert_array_equal(m2.predict(ut), valve_model.predict(ut))
    assert ValveModel.load(path).detector == {"threshold": 0.123, "window": 160}
    assert not hasattr(m2, "detector_")  # the predictor holds no rule: the ValveModel does
    assert m2.cv_curve_ == valve_model.cv_curve_
    assert m2.analysis_ == valve_model.analysis_
    assert m2.n_sigmoids_ == valve_model.n_sigmoids_


def test_load_rejects_bad_files(valve_model: NarxPredictor, tmp_path) -> None:
    path = tmp_path / "m.json"
    valve_model.save(path)
    doc = json.loads(path.read_text())
    with pytest.raises(ModelFileError, match="no such"):
        load_model(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ModelFileError, match="invalid JSON"):
        load_model(tmp_path / "bad.json")
    doc2 = dict(doc, format_version=99)
    (tmp_path / "v.json").write_text(json.dumps(doc2))
    with pytest.raises(ModelFileError, match="version 99"):
        load_model(tmp_path / "v.json")
    doc3 = json.loads(json.dumps(doc))
    doc3["weights"]["linear"] = [1.0]
    (tmp_path / "s.json").write_text(json.dumps(doc3))
    with pytest.raises(ModelFileError, match=r"weights\.linear.*shape"):
        load_model(tmp_path / "s.json")


def test_linear_system_is_recovered() -> None:
    g = np.random.default_rng(0)
    u = band_limited_uniform(2000, rng=g)
    y = np.empty_like(u)
    y[0] = 0.5
    for k in range(1, u.size):
        y[k] = 0.8 * y[k - 1] + 0.2 * u[k - 1]
    m = NarxPredictor(n_sigmoids=0, n_starts=1, analysis=False, rng=0).fit(u, y)
    s = m.scaling_
    w = m.theta_[1:3] / s.x_scale
    b = m.theta_[0] - np.sum(w * s.x_offset)
    np.testing.assert_allclose(w, [0.2, 0.8], atol=1e-6)
    assert abs(b) < 1e-6


def test_free_run_stays_bounded(valve_model: NarxPredictor) -> None:
    g = np.random.default_rng(9)
    u = g.uniform(-0.5, 1.5, size=(20, 300))  # even outside the training range
    yhat = valve_model.predict(u)
    s = valve_model.scaling_
    assert np.all(np.isfinite(yhat))
    assert np.all((yhat >= s.y_low) & (yhat <= s.y_high))


def test_unfitted_and_bad_parameters() -> None:
    with pytest.raises(NotFittedError):
        NarxPredictor().predict(np.zeros(10))
    u, y = _valve(1, n=300)
    with pytest.raises(ParameterError, match="n_sigmoids"):
        NarxPredictor(n_sigmoids=-1).fit(u, y)
    with pytest.raises(ParameterError, match="'na'"):
        NarxPredictor(na=0).fit(u, y)
    with pytest.raises(ParameterError, match="same shapes"):
        NarxPredictor().fit(u, y[:-1])


def _noisy_first_order(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = np.empty(n)
    y[0] = 0.5
    for k in range(1, n):
        y[k] = 0.6 * y[k - 1] + 0.4 * (0.5 + 0.4 * np.tanh(4.0 * (u[k - 1] - 0.5)))
    return u, y + 0.03 * g.normal(size=n)


@pytest.fixture(scope="module")
def ensemble_model() -> NarxPredictor:
    # short, noisy records and more units than needed: the fits differ by start,
    # and averaging some of them validates better than the best one alone
    u, y = _noisy_first_order(1, 400)
    uv, yv = _noisy_first_order(2, 400)
    return NarxPredictor(n_sigmoids=8, n_starts=4, n_average=4, analysis=False, rng=1).fit(
        u, y, uv, yv
    )


def _single(model: NarxPredictor, row: np.ndarray) -> NarxPredictor:
    m = NarxPredictor(na=model.na, nb=model.nb, n_sigmoids=model.n_sigmoids_)
    m.orders_, m.scaling_, m.n_sigmoids_ = model.orders_, model.scaling_, model.n_sigmoids_
    m.theta_ = row.copy()
    return m


def test_ensemble_predicts_the_mean_of_its_members(ensemble_model: NarxPredictor) -> None:
    m = ensemble_model
    k = m.members_.shape[0]
    assert m.fit_result_ is not None
    assert k == m.fit_result_.n_members > 1
    np.testing.assert_array_equal(m.members_[0], m.theta_)
    assert m.fit_result_.validation_nrmse < m.fit_result_.best_single_validation_nrmse
    ut, yt = _valve(6, n=400, noise=0.01)
    for mode in ("free-run", "one-step"):
        each = [_single(m, row).predict(ut, yt, mode=mode) for row in m.members_]
        np.testing.assert_allclose(m.predict(ut, yt, mode=mode), np.mean(each, axis=0))
    assert m.n_params_ == k * m.members_.shape[1]


def test_ensemble_file_round_trip(ensemble_model: NarxPredictor, tmp_path) -> None:
    path = tmp_path / "e.json"
    ensemble_model.save(path)
    doc = json.loads(path.read_text())
    assert doc["format_version"] == 2
    assert len(doc["members"]) == ensemble_model.members_.shape[0] - 1
    m2 = load_model(path)
    ut, _ = _valve(7, n=400)
    np.testing.assert_array_equal(m2.predict(ut), ensemble_model.predict(ut))
    np.testing.assert_array_equal(m2.members_, ensemble_model.members_)
    del doc["members"]
    (tmp_path / "no_members.json").write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match="members"):
        load_model(tmp_path / "no_members.json")


def test_single_model_file_stays_version_1(valve_model: NarxPredictor, tmp_path) -> None:
    doc = json.loads(valve_model.save(tmp_path / "m.json").read_text())
    assert doc["format_version"] == 1
    assert "members" not in doc
    assert valve_model.members_.shape[0] == 1


def test_n_average_must_be_positive() -> None:
    u, y = _valve(1, n=300)
    with pytest.raises(ParameterError, match="n_average"):
        NarxPredictor(n_average=0).fit(u, y)


def test_stall_tol_is_saved(tmp_path) -> None:
    u = np.linspace(0.2, 0.8, 300) + 0.1 * np.sin(np.arange(300) / 7)
    y = np.convolve(u, [0.5, 0.5])[:300]
    m = NarxPredictor(n_sigmoids=0, n_starts=1, analysis=False, stall_tol=1e-6).fit(u, y)
    m.save(tmp_path / "m.json")
    assert load_model(tmp_path / "m.json").stall_tol == 1e-6
