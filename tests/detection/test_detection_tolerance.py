"""The tolerance threshold: known quantiles, coverage of the bound, surrogates, round trips."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal, stats

from valvewatch._errors import ModelFileError, ParameterError
from valvewatch.detection import (
    ResidualProcess,
    ToleranceThreshold,
    calibrate_tolerance_rule,
    detect,
    fit_references,
    quadratic_form_quantile,
    rule_from_dict,
    surrogate_input,
)
from valvewatch.detection._references import _drop_block
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import FaultSpec, simulate

W = 160


def ar1(n: int, phi: float, rng: np.random.Generator, sigma: float = 1.0) -> np.ndarray:
    """Stationary AR(1) with unit (or ``sigma^2``) variance."""
    e = signal.lfilter([1.0], [1.0, -phi], rng.standard_normal(n + 1000))[1000:]
    return sigma * np.sqrt(1.0 - phi**2) * e


def toeplitz_ar1(phi: float, n: int = W) -> np.ndarray:
    lag = np.arange(n)
    return phi ** np.abs(lag[:, None] - lag[None, :])


@pytest.mark.parametrize("prob", [0.5, 0.95, 0.99, 0.999])
def test_white_residual_energy_is_sigma2_chi2(prob):
    sigma2 = 3.7e-6
    q = quadratic_form_quantile(prob, sigma2 * np.eye(W))
    assert q == pytest.approx(sigma2 * stats.chi2.ppf(prob, W), rel=1e-9)


def test_constant_mean_gives_the_noncentral_chi2_quantile():
    sigma2, mu = 2.0, 0.3
    q = quadratic_form_quantile(0.99, sigma2 * np.eye(W), np.full((1, W), mu))
    exact = sigma2 * stats.ncx2.ppf(0.99, W, W * mu**2 / sigma2)
    assert q == pytest.approx(exact, rel=2e-3)


@pytest.mark.parametrize("phi", [0.3, 0.6, 0.9])
def test_ar1_quantile_matches_monte_carlo(phi):
    g = np.random.default_rng(1)
    n = 20000
    e = ar1(n * W, phi, g).reshape(n, W)
    mc = np.quantile((e**2).sum(axis=1), 0.99)
    assert quadratic_form_quantile(0.99, toeplitz_ar1(phi)) == pytest.approx(mc, rel=0.02)


def test_mixture_quantile_solves_the_mean_cdf():
    g = np.random.default_rng(2)
    cov = 0.5 * toeplitz_ar1(0.4)
    d = np.r_[np.zeros((30, W)), 0.4 * g.standard_normal((10, W))]
    q = quadratic_form_quantile(0.99, cov, d)
    # Monte Carlo of the mixture: a window drawn at random, plus Gaussian noise
    n = 40000
    chol = np.linalg.cholesky(cov)
    e = g.standard_normal((n, W)) @ chol.T + d[g.integers(0, len(d), n)]
    assert q == pytest.approx(np.quantile((e**2).sum(axis=1), 0.99), rel=0.03)
    # larger than the quantile of the noise-only windows, smaller than the noisiest one
    assert quadratic_form_quantile(0.99, cov) < q < quadratic_form_quantile(0.99, cov, d[30:])


def test_residual_process_estimates_ar1():
    g = np.random.default_rng(4)
    r = ar1(200000, 0.7, g, sigma=0.01)
    p = ResidualProcess([r], W)
    assert p.acf[0] == 1.0 and p.acf[1] == pytest.approx(0.7, abs=0.01)
    assert p.variance == pytest.approx(1e-4, rel=0.03)
    # Bartlett: n_eff = n / (1 + 2 sum phi^2h) = n (1 - phi^2) / (1 + phi^2)
    assert p.n_eff == pytest.approx(200000 * 0.51 / 1.49, rel=0.05)
    assert p.variance < p.variance_ucb < 1.05 * p.variance
    white = ResidualProcess([g.standard_normal(50000)], W)
    assert white.n_eff == pytest.approx(50000, rel=0.01)


def test_residual_process_refuses_too_short_records():
    with pytest.raises(ParameterError, match="at least 320 held-out samples"):
        ResidualProcess([np.zeros(100), np.zeros(100)], W)


@pytest.mark.slow
def test_bound_covers_the_true_quantile_at_the_stated_confidence():
    """Over many short AR(1) records the threshold is above the true 99 % quantile in
    about 95 % of them (the variance bound's confidence; the correlation is estimated)."""
    phi, n_records = 0.5, 250
    true_q = quadratic_form_quantile(0.99, toeplitz_ar1(phi))
    g = np.random.default_rng(3)
    covered = [
        ToleranceThreshold(0.01).fit_residuals([ar1(750, phi, g)]).threshold_ >= true_q
        for _ in range(n_records)
    ]
    rate = float(np.mean(covered))
    assert 0.92 <= rate < 1.0  # a bound that always covered would be needlessly high


def test_point_estimate_would_not_cover():
    """The same records with the point estimate of the variance cover only about half."""
    phi = 0.5
    true_q = quadratic_form_quantile(0.99, toeplitz_ar1(phi))
    g = np.random.default_rng(3)
    hits = []
    for _ in range(120):
        p = ResidualProcess([ar1(750, phi, g)], W)
        lag = np.arange(W)
        cov = p.variance * p.acf[np.abs(lag[:, None] - lag[None, :])]
        hits.append(quadratic_form_quantile(0.99, cov) >= true_q)
    assert 0.3 < np.mean(hits) < 0.7


def test_empirical_threshold_when_enough_separate_windows():
    g = np.random.default_rng(5)
    r = 0.002 * g.standard_normal(400 * W)
    rule = ToleranceThreshold(0.01).fit_residuals([r])
    assert rule.method_ == "empirical" and rule.details_["held_out_windows"] == 400
    e = (r.reshape(-1, W) ** 2).sum(axis=1)
    assert rule.threshold_ == pytest.approx(rule.details_["empirical_threshold"])
    assert np.mean(e > rule.threshold_) <= 0.01
    short = ToleranceThreshold(0.01).fit_residuals([r[: 20 * W]])
    assert short.method_ == "model"
    assert short.threshold_ == pytest.approx(short.details_["model_threshold"])


def test_round_trip_and_registry():
    g = np.random.default_rng(6)
    rule = ToleranceThreshold(0.02, confidence=0.9).fit_residuals([g.standard_normal(1000)])
    d = json.loads(json.dumps(rule.to_dict()))
    again = rule_from_dict(d)
    assert isinstance(again, ToleranceThreshold)
    assert again.threshold_ == rule.threshold_ and again.method_ == rule.method_
    assert again.false_alarm_rate == 0.02 and again.confidence == 0.9
    x = np.abs(g.standard_normal((50, 3))) * 200
    assert np.array_equal(again.predict(x), x[:, 2] > rule.threshold_)
    with pytest.raises(ModelFileError, match="positive finite threshold"):
        ToleranceThreshold.from_dict({**d, "threshold": float("nan")})
    with pytest.raises(ModelFileError, match="incomplete"):
        ToleranceThreshold.from_dict({"rule": "tolerance"})


@pytest.mark.parametrize(
    ("name", "value"), [("false_alarm_rate", 0.0), ("false_alarm_rate", 1.5), ("confidence", 1.0)]
)
def test_bad_parameters_name_the_parameter(name, value):
    rule = ToleranceThreshold(**{name: value})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=name):
        rule.fit_residuals([np.ones(1000)])


def test_surrogate_of_a_piecewise_constant_input_reuses_its_levels_and_holds():
    u = band_limited_uniform(3000, rng=7)
    s = surrogate_input([u[:2000], u[2000:]], 10000, rng=1)
    assert s.shape == (10000,)
    assert set(np.unique(s)) <= set(np.unique(u))
    ch = np.flatnonzero(np.diff(s) != 0) + 1
    holds = np.diff(ch)
    ch_u = np.flatnonzero(np.diff(u) != 0) + 1
    assert holds.max() <= 2 * np.diff(np.r_[0, ch_u, u.size]).max()  # equal levels can meet
    assert np.array_equal(s, surrogate_input([u[:2000], u[2000:]], 10000, rng=1))
    assert not np.array_equal(s[:3000], u)


def test_surrogate_of_a_smooth_input_keeps_its_values_and_spectrum_shape():
    g = np.random.default_rng(8)
    u = 0.5 + 0.1 * ar1(2048, 0.95, g)
    s = surrogate_input([u], 2048, rng=2)
    assert np.array_equal(np.sort(s), np.sort(u))
    assert not np.array_equal(s, u)
    r1 = np.corrcoef(s[:-1], s[1:])[0, 1]
    assert r1 == pytest.approx(np.corrcoef(u[:-1], u[1:])[0, 1], abs=0.05)


def test_drop_block_removes_samples_across_segments():
    segs = [np.arange(0, 5.0), np.arange(5, 12.0), np.arange(12, 15.0)]
    out = _drop_block(segs, 3, 9)
    assert [list(x) for x in out] == [[0, 1, 2], [9, 10, 11], [12, 13, 14]]
    assert _drop_block(segs, 0, 15) == []
    assert [list(x) for x in _drop_block(segs, 12, 15)] == [list(range(5)), list(range(5, 12))]


class ExactValve:
    """A predictor that is the simulator itself: its free-run error is zero."""

    n_init_ = 1

    def predict(self, u, y_init=None, *, mode="free-run"):
        u = np.asarray(u)
        y0 = np.asarray(y_init)[..., 0]
        if u.ndim == 1:
            return simulate(u, y0=float(y0))
        return np.stack([simulate(ui, y0=float(y0i)) for ui, y0i in zip(u, y0, strict=True)])


def test_exact_predictor_threshold_is_the_noise_chi2_bound():
    g = np.random.default_rng(9)
    u = band_limited_uniform(1500, rng=g)
    sigma = 0.002
    y = simulate(u, noise_std=sigma, rng=g)
    pred = ExactValve()
    rule = calibrate_tolerance_rule(pred, u, y, references=[pred, pred])
    # references equal to the model: no model error; white noise plus the first sample
    chi = sigma**2 * stats.chi2.ppf(0.99, W)
    assert 0.8 * chi < rule.threshold_ < 1.6 * chi
    assert rule.details_["references"] == 2


@pytest.mark.slow
def test_reference_fits_and_default_train_rule_on_the_paper_valve():
    """Calibrated on 1000 held-out samples of the paper's valve: fresh healthy windows are
    flagged at no more than about the stated rate, a -2 kPa offset always."""
    g = np.random.default_rng(10)
    u = band_limited_uniform(4000, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    model = NarxPredictor(n_sigmoids=4, n_starts=1, analysis=False, rng=0)
    model.fit(u[:3000], y[:3000], u[3000:], y[3000:])
    refs = fit_references(
        model, [u[:3000]], [y[:3000]], [u[3000:]], [y[3000:]], n_references=2, n_folds=2
    )
    assert len(refs) == 4 and all(r.n_sigmoids_ == 4 for r in refs)
    rule = calibrate_tolerance_rule(
        model, u[3000:], y[3000:], references=refs, surrogate_from=[u[:3000], u[3000:]]
    )
    assert rule.method_ == "model" and rule.details_["references"] == 4
    uf = band_limited_uniform(32000, rng=g)
    healthy = detect(model, uf, simulate(uf, noise_std=0.002, rng=g), rule)
    assert healthy.faulty.mean() <= 0.02
    faults = [FaultSpec("pressure_offset", -2.0)]
    yf = np.clip(simulate(uf, faults=faults, noise_std=0.002, rng=g), 0, 1)
    assert detect(model, uf, yf, rule).faulty.mean() > 0.95


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    phi=st.floats(0.0, 0.9),
    scale=st.floats(1e-3, 1e3),
    mu=st.floats(-0.5, 0.5),
    p=st.floats(0.5, 0.999),
)
def test_quantile_scales_with_the_residual_and_grows_with_the_level(phi, scale, mu, p):
    cov = toeplitz_ar1(phi, 40)
    d = np.full((2, 40), mu)
    d[1] *= 2.0
    q = quadratic_form_quantile(p, cov, d)
    # residual c (d + e): energy c^2 |d + e|^2
    assert quadratic_form_quantile(p, scale**2 * cov, scale * d) == pytest.approx(
        scale**2 * q, rel=1e-6
    )
    assert quadratic_form_quantile(min(p + 0.0005, 0.9999), cov, d) >= q
    assert q >= quadratic_form_quantile(p, cov, d[:1]) - 1e-12  # a larger mean, a larger tail


def test_a_smaller_false_alarm_rate_gives_a_higher_threshold():
    r = ar1(1500, 0.4, np.random.default_rng(11), sigma=0.003)
    t = [ToleranceThreshold(a).fit_residuals([r]).threshold_ for a in (0.1, 0.05, 0.01, 0.001)]
    assert t == sorted(t) and len(set(t)) == 4


@pytest.mark.slow
def test_reference_fits_keep_the_chosen_orders_and_do_not_search_them_again():
    g = np.random.default_rng(3)
    u = band_limited_uniform(2400, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    kw = {"n_sigmoids": 2, "n_starts": 1, "analysis": False, "selection": "nrmse", "rng": 0}
    model = NarxPredictor(na="auto", nb="auto", nk="auto", n_du=0, **kw)
    model.fit(u[:1800], y[:1800], u[1800:], y[1800:])
    assert model.fit_result_.order_search  # the model searched its orders
    refs = fit_references(
        model, [u[:1800]], [y[:1800]], [u[1800:]], [y[1800:]], n_references=1, n_folds=2
    )
    assert len(refs) == 3
    for r in refs:
        assert r.orders_ == model.orders_
        assert not r.fit_result_.order_search  # fitted at the model's orders
