"""Choosing among final fits: validation NRMSE or the tail of the healthy window energies."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.model._fit import FitSettings, candidate_pool, prepare, window_energy_quantile
from valvewatch.model._network import Orders
from valvewatch.valve import simulate


def test_window_energy_quantile_known_answers() -> None:
    r = np.array([1.0, 1.0, 2.0, 0.0, 3.0, 0.0])
    starts, stops = np.array([0]), np.array([6])
    # windows of 2: energies 2, 5, 4, 9, 9
    assert window_energy_quantile(r, starts, stops, 2, 1.0) == 9.0
    assert window_energy_quantile(r, starts, stops, 2, 0.0) == 2.0
    assert window_energy_quantile(r, starts, stops, 2, 0.5) == 5.0


def test_windows_never_cross_a_segment_bound() -> None:
    r = np.array([0.0, 0.0, 5.0, 5.0, 0.0, 0.0])
    # the large values straddle the bound at 3: no window of 2 holds both
    q = window_energy_quantile(r, np.array([0, 3]), np.array([3, 6]), 2, 1.0)
    assert q == 25.0
    assert np.isnan(window_energy_quantile(r, np.array([0, 3]), np.array([3, 6]), 4, 1.0))


@pytest.fixture(scope="module")
def data():
    g = np.random.default_rng(7)
    u = band_limited_uniform(900, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    uv = band_limited_uniform(600, rng=g)
    yv = simulate(uv, noise_std=0.002, rng=g)
    return u, y, uv, yv


def _settings(selection: str, starts: int) -> FitSettings:
    return FitSettings(
        n_starts=2, n_average=1, max_iter=15, sweep_iter=10, prefit_iter=10, stall_tol=0.0,
        alpha=0.0, cv_tol=0.05, init_along=1.0, selection=selection, selection_starts=starts,
        selection_window=160, selection_quantile=0.99,
    )  # fmt: skip


def test_detection_ranks_stable_fits_by_the_energy_quantile(data) -> None:
    p = prepare(*data, Orders(1, 1, 1, 0), val_fraction=0.25, clip_margin=0.1, alpha=0.0)
    s = _settings("detection", 3)
    pool = candidate_pool(p, 2, None, 4, np.random.default_rng(1), s, lambda _l: None)
    assert len(pool) == 2 + 3
    stable = [c for c in pool if c.stable]
    assert stable and pool[0].score == min(c.score for c in stable)
    for c in pool:  # the score is the quantile of this fit's validation windows
        assert c.score == pytest.approx(p.energy_quantile(p.val, [c.result.x], c.n_sigmoids, s))


def test_nrmse_selection_adds_no_starts_and_ranks_by_error(data) -> None:
    p = prepare(*data, Orders(1, 1, 1, 0), val_fraction=0.25, clip_margin=0.1, alpha=0.0)
    pool = candidate_pool(
        p, 2, None, 4, np.random.default_rng(1), _settings("nrmse", 3), lambda _l: None
    )
    assert len(pool) == 2
    stable = [c for c in pool if c.stable]
    assert pool[0].val_error == min(c.val_error for c in stable)
    assert all(c.score == c.val_error for c in pool)


def test_estimator_records_the_criterion(data) -> None:
    kw = dict(sigmoid_grid=(0, 2), n_starts=1, max_iter=10, sweep_iter=5, analysis=False, rng=2)
    det = NarxPredictor(selection="detection", selection_starts=2, **kw).fit(*data)
    fr = det.fit_result_
    assert fr is not None and fr.selection == "detection"
    assert fr.validation_energy_quantile is not None and fr.validation_energy_quantile > 0
    assert fr.n_starts == 1 + 2  # the swept network of the chosen size, and 2 fresh of N = 2
    plain = NarxPredictor(selection="nrmse", **kw).fit(*data)
    assert plain.fit_result_ is not None and plain.fit_result_.selection == "nrmse"
    assert plain.fit_result_.validation_energy_quantile is None


def test_bad_selection_is_refused(data) -> None:
    with pytest.raises(ValueError, match="'selection' parameter"):
        NarxPredictor(selection="aic").fit(*data)
