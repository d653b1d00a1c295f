"""The plain-Python free run gives the compiled kernel's numbers bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.model import NarxPredictor, _prediction
from valvewatch.model._kernels import free_run_batch
from valvewatch.model._network import Orders, extra_lags, free_run_python, n_params, no_extra


@settings(max_examples=40, deadline=None)
@given(
    na=st.integers(1, 3),
    nb=st.integers(1, 3),
    nk=st.integers(0, 2),
    n_du=st.integers(0, 2),
    n_sig=st.integers(0, 8),
    extra=st.lists(st.tuples(st.integers(1, 3), st.integers(0, 3)), max_size=3),
    weight_scale=st.sampled_from([0.3, 1.0, 400.0]),  # 400: exp overflows, tanh is +-1
    seed=st.integers(0, 2**31),
)
def test_python_free_run_equals_the_kernel(na, nb, nk, n_du, n_sig, extra, weight_scale, seed):
    rng = np.random.default_rng(seed)
    o = Orders(na=na, nb=nb, nk=nk, n_du=n_du, extra=tuple(extra))
    d = o.n_regressors
    theta = rng.normal(0.0, weight_scale, n_params(d, n_sig))
    u = rng.uniform(0.0, 1.0, (2, 300))
    v = rng.uniform(0.0, 1.0, (2, 300, o.n_extra)) if extra else no_extra(300, 2)
    y0 = rng.uniform(0.0, 1.0, (2, o.max_lag))
    off, scale = rng.normal(0.0, 0.1, d), rng.uniform(0.5, 2.0, d)
    e_nb, e_nk = extra_lags(o)
    args = (o.na, o.nb, o.nk, o.n_du, e_nb, e_nk, off, scale, -0.1, 1.1, n_sig)
    compiled, plain = np.empty_like(u), np.empty_like(u)
    free_run_batch(theta, u, v, y0, *args, compiled)
    free_run_python(theta, u, v, y0, *args, plain)
    assert np.array_equal(compiled, plain)
    assert np.all((plain[:, o.max_lag :] >= -0.1) & (plain[:, o.max_lag :] <= 1.1))


def test_extra_input_lags_follow_the_lagged_outputs_on_both_paths():
    # regressors u[k-1], y[k-1], v[k-1], v[k-2]: a linear network that reads only the
    # extra input gives 0.1 + 0.5 v[k-1] + 0.25 v[k-2], a known answer
    o = Orders(na=1, nb=1, nk=1, extra=((2, 1),))
    assert o.names() == ["u[k-1]", "y[k-1]", "u2[k-1]", "u2[k-2]"] and o.max_lag == 2
    theta = np.array([0.1, 0.0, 0.0, 0.5, 0.25])
    rng = np.random.default_rng(1)
    u, v = rng.uniform(0.0, 1.0, (1, 50)), rng.uniform(0.0, 1.0, (1, 50, 1))
    y0 = np.array([[0.3, 0.4]])
    args = (1, 1, 1, 0, *extra_lags(o), np.zeros(4), np.ones(4), -10.0, 10.0, 0)
    want = np.concatenate([[0.3, 0.4], 0.1 + 0.5 * v[0, 1:-1, 0] + 0.25 * v[0, :-2, 0]])
    for run in (free_run_batch, free_run_python):
        out = np.empty_like(u)
        run(theta, u, v, y0, *args, out)
        np.testing.assert_allclose(out[0], want, rtol=0, atol=1e-15)


def test_a_fitted_model_predicts_the_same_on_both_paths(monkeypatch):
    rng = np.random.default_rng(3)
    u = rng.uniform(0.0, 1.0, 1500)
    y = np.empty_like(u)
    y[0] = 0.5
    for k in range(1, u.size):
        y[k] = 0.8 * y[k - 1] + 0.2 * np.tanh(2.0 * u[k - 1])
    model = NarxPredictor(na=1, nb=1, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)
    monkeypatch.setattr(_prediction, "_kernel_loaded", lambda: False)
    monkeypatch.setattr(_prediction, "_python_work", 0)
    monkeypatch.setattr(_prediction, "PYTHON_RUN_LIMIT", 10**12)
    plain = model.predict(u, y)
    monkeypatch.setattr(_prediction, "PYTHON_RUN_LIMIT", -1)
    compiled = model.predict(u, y)
    assert np.array_equal(plain, compiled)
    assert model.score(u, y) > 90.0


def test_a_multi_input_model_predicts_the_same_on_both_paths(monkeypatch):
    rng = np.random.default_rng(4)
    u, v = rng.uniform(0.0, 1.0, 1500), rng.uniform(0.0, 1.0, 1500)
    y = np.empty_like(u)
    y[0] = 0.5
    for k in range(1, u.size):
        y[k] = 0.7 * y[k - 1] + 0.2 * np.tanh(2.0 * u[k - 1]) + 0.1 * v[k - 1]
    model = NarxPredictor(na=1, nb=1, n_sigmoids=2, n_starts=1, analysis=False, rng=0)
    model.fit(u, y, extra=v[:, None])
    assert model.orders_.extra == ((1, 1),)
    monkeypatch.setattr(_prediction, "_kernel_loaded", lambda: False)
    monkeypatch.setattr(_prediction, "_python_work", 0)
    monkeypatch.setattr(_prediction, "PYTHON_RUN_LIMIT", 10**12)
    plain = model.predict(u, y, extra=v[:, None])
    monkeypatch.setattr(_prediction, "PYTHON_RUN_LIMIT", -1)
    compiled = model.predict(u, y, extra=v[:, None])
    assert np.array_equal(plain, compiled)
    assert model.score(u, y, extra=v[:, None]) > 90.0


@pytest.mark.parametrize("loaded", [False, True])
def test_python_runs_short_records_until_its_budget_is_spent_or_the_kernel_is_loaded(
    loaded, monkeypatch
):
    calls: list[str] = []
    monkeypatch.setattr(_prediction, "_kernel_loaded", lambda: loaded)
    monkeypatch.setattr(_prediction, "_python_work", 0)
    real = _prediction.free_run_python

    def spy(*args):
        calls.append("python")
        real(*args)

    monkeypatch.setattr(_prediction, "free_run_python", spy)
    o = Orders(na=1, nb=1, nk=1)
    net = _prediction.Network(
        o,
        _prediction.Scaling(np.zeros(2), np.ones(2), -0.1, 1.1),
        1,
        np.array([[0.0, 0.5, 0.4, 0.1, 0.0, 1.0, 1.0]]),
    )
    u = np.full((1, 50), 0.5)  # 50 samples x 7 parameters = 350 sample-parameters a run
    monkeypatch.setattr(_prediction, "PYTHON_RUN_LIMIT", 700)
    outs = [net.free_run(u, np.array([[0.2]])) for _ in range(3)]
    assert calls == ([] if loaded else ["python", "python"])  # the third run: the kernel
    assert all(np.array_equal(outs[0], x) for x in outs)
    assert outs[0][0, 0] == 0.2 and np.isfinite(outs[0]).all()
