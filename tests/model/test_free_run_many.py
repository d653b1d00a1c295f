"""Many valves' free runs in one call give each valve's own free run, to the bit."""

from __future__ import annotations

import numpy as np

from valvewatch.excitation import band_limited_uniform
from valvewatch.model import FreeRun, NarxPredictor, _kernels, free_run_many
from valvewatch.model._prediction import Network
from valvewatch.valve import simulate


def _fit(seed: int, na: int, nb: int, n_sigmoids: int) -> NarxPredictor:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(800, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    return NarxPredictor(
        na=na, nb=nb, n_sigmoids=n_sigmoids, n_starts=1, analysis=False, rng=seed
    ).fit(u, y)


def _load_kernel() -> None:
    """The compiled kernel loaded in this process, as in a monitor that has run a while
    (before that, every run is the Python one, and there is nothing to batch)."""
    m = _fit(9, 1, 1, 1)
    m.predict(band_limited_uniform(30_000, rng=0))
    assert _kernels.free_run_batch.signatures


def test_batched_free_runs_equal_each_valves_own(monkeypatch):
    _load_kernel()
    a, b, c = _fit(1, 2, 2, 2), _fit(2, 2, 2, 2), _fit(3, 1, 1, 3)
    # an ensemble of two members (a network of another shape: its own group)
    na = a.network_
    ens = Network(
        na.orders, na.scaling, na.n_sigmoids, np.stack([na.members[0], b.network_.members[0]])
    )
    runs = [a.free_runner(), b.free_runner(), c.free_runner(), FreeRun(ens)]
    runs = [runs[k % 4] for k in range(12)]
    g = np.random.default_rng(4)
    # records of different lengths, one shorter than the lag (run by itself)
    sizes = [31, 1, 30, 17, 160, 29, 31, 5, 2, 44, 30, 30]
    u = [g.uniform(0, 1, n) for n in sizes]
    y0 = [g.uniform(0.2, 0.8, r.lag) for r in runs]
    calls = []
    rows = _kernels.free_run_rows
    monkeypatch.setattr(_kernels, "free_run_rows", lambda *x: calls.append(1) or rows(*x))
    got = free_run_many(runs, u, y0)
    for r, ui, y0i, out in zip(runs, u, y0, got, strict=True):
        want = r(ui, y0i)
        assert out.shape == want.shape
        np.testing.assert_array_equal(out, want)  # bit for bit
    # three shapes in the kernel, the ensemble's two members one call each: 4 calls, not 12
    assert len(calls) == 4
    assert np.ptp(np.concatenate(got)) > 0.1  # real predictions, not the initial states
