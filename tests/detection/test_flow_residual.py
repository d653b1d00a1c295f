"""The static flow model of the second residual, and the pass-through predictor."""

import numpy as np
import pytest

from valvewatch._errors import ModelFileError, NotFittedError, ParameterError
from valvewatch.detection import (
    FLOW_FEATURES,
    FlowRegression,
    GivenPrediction,
    calibrate_one_class_rule,
    residual,
)
from valvewatch.detection._flow_residual import flow_features

RNG = np.random.default_rng(3)
N = 600
X = RNG.uniform(0.2, 0.9, N)
P1 = 0.875 + 0.04 * np.sin(np.arange(N) / 7.0)
P2 = 0.65 + 0.006 * np.sin(np.arange(N) / 1.3)
TRUE = np.array([2.2, -5.0, 0.3, -0.1, 0.5, 0.2])


def _flow(coef=TRUE):
    return np.exp(flow_features(X, P1, P2) @ coef)


def test_recovers_the_coefficients_of_an_exact_flow_law():
    f = _flow()
    assert f.max() > 1.0  # part of the record saturates the transducer
    m = FlowRegression().fit(X, P1, P2, np.clip(f, 0, 1))
    np.testing.assert_allclose(m.coef_, TRUE, rtol=1e-8, atol=1e-8)
    assert m.n_fit_ == int(np.sum((f > 0.02) & (f < 0.97)))
    # the prediction saturates where the reading does
    np.testing.assert_allclose(m.predict(X, P1, P2), np.clip(f, 0, 1), atol=1e-9)
    assert m.rms_ < 1e-9


def test_square_root_law_is_in_the_features():
    # F = c Kvr(X) sqrt(dp): coefficient 0.5 on log(p1 - p2), none on log(p1)
    coef = np.array([0.8, -5.0, 0.0, 0.0, 0.5, 0.0])
    m = FlowRegression().fit(X, P1, P2, np.clip(_flow(coef), 0, 1))
    assert m.coef_[FLOW_FEATURES.index("log(p1 - p2)")] == pytest.approx(0.5, abs=1e-8)
    assert m.coef_[FLOW_FEATURES.index("log(p1)")] == pytest.approx(0.0, abs=1e-8)


def test_a_lower_flow_gives_a_negative_residual():
    f = np.clip(_flow(), 0, 1)
    m = FlowRegression().fit(X, P1, P2, f)
    leak = f * 0.9  # 10 % of the flow lost
    r = leak - m.predict(X, P1, P2)
    unsat = f < 0.97
    assert np.all(r[unsat] < 0)


def test_round_trip_and_refusals():
    m = FlowRegression().fit(X, P1, P2, np.clip(_flow(), 0, 1))
    m2 = FlowRegression.from_dict(m.to_dict())
    np.testing.assert_array_equal(m2.predict(X, P1, P2), m.predict(X, P1, P2))
    with pytest.raises(ModelFileError):
        FlowRegression.from_dict({"format": "something else"})
    bad = m.to_dict() | {"features": ["1", "x"]}
    with pytest.raises(ModelFileError, match="features"):
        FlowRegression.from_dict(bad)
    with pytest.raises(NotFittedError):
        FlowRegression().predict(X, P1, P2)
    with pytest.raises(ParameterError, match="'p2'"):
        FlowRegression().fit(X, P1, P2[:-1], X)
    with pytest.raises(ParameterError, match="at least 20 samples"):
        FlowRegression().fit(X, P1, P2, np.ones(N))
    with pytest.raises(ParameterError, match="fit_range"):
        FlowRegression((0.9, 0.1)).fit(X, P1, P2, X)


def test_given_prediction_gives_the_difference_as_residual():
    u = np.linspace(0.1, 0.9, 50)
    y = u + 0.01 * np.cos(np.arange(50))
    r, yhat = residual(GivenPrediction("flow"), u, y)
    np.testing.assert_array_equal(yhat, u)
    assert r[0] == 0.0
    np.testing.assert_allclose(r[1:], (y - u)[1:])
    with pytest.raises(ParameterError):
        GivenPrediction().predict(u, mode="one-step")  # type: ignore[arg-type]


def test_given_prediction_calibrates_like_any_predictor():
    g = np.random.default_rng(0)
    u = np.full(4000, 0.5)
    y = u + g.normal(0, 0.01, u.size)
    rule = calibrate_one_class_rule(GivenPrediction(), u, y, false_alarm_rate=0.01, window=20)
    # the 99 % quantile of a sum of 20 squared N(0, 0.01^2): chi2(20) 0.99 = 37.6
    assert rule.threshold_ == pytest.approx(37.6 * 1e-4, rel=0.15)


def test_spread_recovers_a_known_noise_law():
    g = np.random.default_rng(11)
    n = 20000
    x = g.uniform(0.3, 0.9, n)
    p1, p2 = np.full(n, 0.875), np.full(n, 0.65)
    f0 = np.exp(flow_features(x, p1, p2) @ TRUE)
    # variance 0.002^2 + (0.03 F)^2: a constant and a relative part
    f = f0 + g.normal(0, 1, n) * np.sqrt(0.002**2 + (0.03 * f0) ** 2)
    keep = (f0 < 0.9) & (f0 > 0.05)
    m = FlowRegression().fit(x[keep], p1[keep], p2[keep], f[keep])
    a, b = m.spread_
    assert np.sqrt(a) == pytest.approx(0.002, rel=0.2)
    assert np.sqrt(b) == pytest.approx(0.03, rel=0.1)
    np.testing.assert_allclose(m.spread([0.0, 0.5]), np.sqrt(a + b * np.array([0.0, 0.25])))
    assert FlowRegression.from_dict(m.to_dict()).spread_ == m.spread_
