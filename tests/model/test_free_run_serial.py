"""The serial free-run kernel (used for small batches) gives the parallel kernel's numbers."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.model._kernels import free_run_batch, free_run_serial
from valvewatch.model._network import extra_lags, no_extra
from valvewatch.valve import simulate


def test_serial_and_parallel_free_run_are_identical():
    g = np.random.default_rng(5)
    u = band_limited_uniform(800, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=3, n_starts=1, analysis=False, rng=1).fit(u, y)
    net = m.network_
    o, s = net.orders, net.scaling
    u2 = np.stack([band_limited_uniform(300, rng=g) for _ in range(4)])
    y0 = g.uniform(0.2, 0.8, size=(4, 2))
    outs = []
    for kernel in (free_run_batch, free_run_serial):
        out = np.empty_like(u2)
        kernel(
            net.members[0], u2, no_extra(300, 4), y0, o.na, o.nb, o.nk, o.n_du, *extra_lags(o),
            s.x_offset, s.x_scale, s.y_low, s.y_high, net.n_sigmoids, out,
        )  # fmt: skip
        outs.append(out)
    np.testing.assert_array_equal(outs[0], outs[1])
    assert np.ptp(outs[0][:, 2:]) > 0.1  # a real prediction, not a constant
    # with extra inputs (a multi-input model's layout) the two kernels agree too
    e_nb, e_nk = np.array([2, 1]), np.array([1, 0])
    d = o.n_regressors + 3
    theta = g.normal(0.0, 0.5, 1 + d + 2 * (2 + d))
    v = g.uniform(0.0, 1.0, (4, 300, 2))
    runs = []
    for kernel in (free_run_batch, free_run_serial):
        out = np.empty_like(u2)
        kernel(
            theta, u2, v, y0, o.na, o.nb, o.nk, o.n_du, e_nb, e_nk,
            np.zeros(d), np.ones(d), s.y_low, s.y_high, 2, out,
        )  # fmt: skip
        runs.append(out)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.ptp(runs[0][:, 2:]) > 0.0  # a run, not the initial state repeated
    # and the estimator's streaming-sized call (serial) equals its batch call (parallel)
    big = band_limited_uniform(30_000, rng=g)
    whole = m.predict(big)
    np.testing.assert_allclose(m.predict(big[:500]), whole[:500], rtol=0, atol=1e-12)


def test_free_runner_gives_predicts_numbers_and_refuses_extra_inputs():
    g = np.random.default_rng(11)
    u = band_limited_uniform(800, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=3, n_starts=2, analysis=False, rng=3).fit(u, y)
    m.predict(np.zeros((8, 30_000)))  # the compiled kernel loaded (the runner's fast path)
    two = NarxPredictor(na=2, nb=2, n_sigmoids=3, n_starts=1, analysis=False, rng=3).fit(u, y)
    two.members_ = np.vstack([two.theta_, 0.9 * two.theta_])  # an ensemble's mean
    for model in (m, two):
        run = model.free_runner()
        for n in (1, 2, 3, 40, 300, 25_000):
            uu = band_limited_uniform(n, rng=g) if n > 2 else g.uniform(0, 1, n)
            y0 = g.uniform(0.2, 0.8, 2)
            want = model.predict(uu, y_init=y0, mode="free-run")
            got = run(uu, y0)
            np.testing.assert_array_equal(got, want)
            assert got.shape == (n,)
    # the initial state given is not changed by the run
    run = m.free_runner()
    y0 = np.array([0.3, 0.4])
    run(band_limited_uniform(50, rng=g), y0)
    assert y0.tolist() == [0.3, 0.4]
    v = g.uniform(0, 1, (800, 1))
    mx = NarxPredictor(na=1, nb=1, n_sigmoids=2, n_starts=1, analysis=False, rng=0)
    mx.fit(u, y, extra=v)
    with pytest.raises(ParameterError, match="single-input"):
        mx.free_runner()
