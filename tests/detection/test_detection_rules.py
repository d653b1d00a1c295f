"""Decision rules: the sigmoid classifier, the common threshold, the one-class threshold."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from valvewatch import ModelFileError, NotFittedError, ParameterError
from valvewatch.detection import (
    CommonThreshold,
    OneClassThreshold,
    SigmoidClassifier,
    conformal_threshold,
    min_calibration_windows,
    rule_from_dict,
)
from valvewatch.evaluation import PhysicalPredictor, rate, simulate_trials, trial_energies
from valvewatch.valve import ValveParams


def _separable(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Energies whose classes differ in the residual energy only, by a margin."""
    g = np.random.default_rng(seed)
    eu = g.uniform(5, 60, 2 * n)
    ey = eu * g.uniform(0.8, 1.2, 2 * n)
    er = np.r_[g.uniform(1e-4, 2e-3, n), g.uniform(5e-3, 1e-1, n)]
    return np.c_[eu, ey, er], np.r_[np.zeros(n, bool), np.ones(n, bool)]


@pytest.mark.parametrize("n_hidden", [0, 3])
def test_classifier_trained_on_separable_energies_separates_them(n_hidden):
    x, lab = _separable(100, 0)
    clf = SigmoidClassifier(n_hidden).fit(x, lab)
    assert clf.training_accuracy_ == 1.0
    x2, lab2 = _separable(500, 1)  # fresh windows from the same classes
    assert np.mean(clf.predict(x2) == lab2) >= 0.99
    p = clf.score(x2)
    assert np.all((p >= 0) & (p <= 1))
    assert p[lab2].min() > p[~lab2].max() - 0.5


def test_classifier_needs_the_residual_dimension():
    # classes equal in E_u and E_y: only E_r separates them, as in the paper's Fig. 3
    x, lab = _separable(100, 2)
    clf = SigmoidClassifier().fit(x[:, [0, 1, 2]], lab)
    x_no_r = x.copy()
    x_no_r[:, 2] = 1e-3
    assert np.mean(clf.predict(x_no_r) == lab) < 0.75


def test_classifier_is_deterministic_and_round_trips():
    x, lab = _separable(60, 3)
    a = SigmoidClassifier(rng=5).fit(x, lab)
    b = SigmoidClassifier(rng=5).fit(x, lab)
    np.testing.assert_array_equal(a.score(x), b.score(x))
    c = rule_from_dict(a.to_dict())
    np.testing.assert_allclose(c.score(x), a.score(x), rtol=1e-12)
    assert isinstance(c, SigmoidClassifier)


def test_classifier_errors():
    x, lab = _separable(20, 4)
    with pytest.raises(NotFittedError):
        SigmoidClassifier().score(x)
    with pytest.raises(ParameterError, match="both healthy and faulty"):
        SigmoidClassifier().fit(x, np.zeros(40, bool))
    with pytest.raises(ParameterError, match="one entry per window"):
        SigmoidClassifier().fit(x, lab[:-1])
    with pytest.raises(ParameterError, match="'n_hidden'"):
        SigmoidClassifier(-1).fit(x, lab)
    with pytest.raises(ParameterError, match="shape"):
        SigmoidClassifier().fit(x[:, :2], lab)
    with pytest.raises(ModelFileError):
        rule_from_dict({"rule": "classifier", "n_hidden": 3})
    with pytest.raises(ModelFileError, match="unknown decision rule"):
        rule_from_dict({"rule": "magic"})


def test_common_threshold_falls_in_the_gap():
    x, lab = _separable(50, 5)
    rule = CommonThreshold().fit(x, lab)
    assert x[~lab, 2].max() < rule.threshold_ < x[lab, 2].min()
    assert rule.training_accuracy_ == 1.0
    np.testing.assert_array_equal(rule.predict(x), lab)
    fixed = CommonThreshold(0.5)
    assert fixed.threshold_ == 0.5 and not fixed.predict(x).any()
    assert rule_from_dict(rule.to_dict()).threshold_ == rule.threshold_


def test_common_threshold_with_overlap_minimises_errors():
    s = np.array([1.0, 2, 3, 4, 5, 6])
    lab = np.array([0, 0, 1, 0, 1, 1], bool)
    x = np.c_[np.ones(6), np.ones(6), s]
    rule = CommonThreshold().fit(x, lab)
    assert rule.training_accuracy_ == pytest.approx(5 / 6)
    assert np.sum(rule.predict(x) != lab) == 1


def test_conformal_threshold_rank_and_minimum_size():
    t = conformal_threshold(np.arange(1, 200), 0.01)
    assert (t.k, t.n, t.threshold) == (198, 199, 198.0)
    assert t.expected_far == pytest.approx(2 / 200)
    # the false-alarm rate of s_(k) is Beta(n + 1 - k, k) = Beta(2, 198): its 2.5 % and 97.5 %
    # quantiles
    assert t.far_interval == pytest.approx(stats.beta(2, 198).ppf([0.025, 0.975]), rel=1e-9)
    assert t.far_interval == pytest.approx((0.0012195, 0.0276787), abs=1e-7)
    assert min_calibration_windows(0.01) == 99
    conformal_threshold(np.arange(99), 0.01)
    with pytest.raises(ParameterError, match="at least 99 healthy calibration windows"):
        conformal_threshold(np.arange(98), 0.01)
    with pytest.raises(ParameterError, match="false_alarm_rate"):
        conformal_threshold(np.arange(98), 1.5)


def test_conformal_false_alarm_rate_holds_on_average_over_calibration_sets():
    # exact false-alarm rate of each threshold from the known distribution
    g = np.random.default_rng(0)
    alpha, n = 0.05, 199
    fars = [
        stats.chi2.sf(conformal_threshold(g.chisquare(8, n), alpha).threshold, 8)
        for _ in range(3000)
    ]
    # E[FAR] = (n + 1 - k) / (n + 1) = 10 / 200 exactly; standard error ~ 3e-4
    assert np.mean(fars) == pytest.approx(0.05, abs=1.5e-3)
    conf = [
        stats.chi2.sf(conformal_threshold(g.chisquare(8, n), alpha, 0.9).threshold, 8)
        for _ in range(2000)
    ]
    assert np.mean(np.array(conf) <= alpha) >= 0.88  # holds for >= 90 % of sets


def test_one_class_meets_its_false_alarm_rate_on_fresh_healthy_trials():
    # an imperfect model of the valve, so the residual is model error plus noise
    pp = PhysicalPredictor(ValveParams(friction=0.045))
    cal = trial_energies(pp, simulate_trials(3000, 0, None, rng=10))
    fresh = trial_energies(pp, simulate_trials(20000, 0, None, rng=11))
    se = np.sqrt(0.01 * 0.99 / len(fresh))  # measurement error of the fresh rate
    for statistic in ("residual", "normalised"):
        rule = OneClassThreshold(0.01, statistic=statistic).fit(cal)
        far = rate(rule.predict(fresh)).value
        lo, hi = rule.calibration_.far_interval
        assert lo <= 0.01 <= hi
        # the measured rate lies where the calibration says this rule's rate is
        assert lo - 3 * se <= far <= hi + 3 * se, (statistic, far, lo, hi)
        again = rule_from_dict(rule.to_dict())
        np.testing.assert_array_equal(again.predict(fresh), rule.predict(fresh))
        # with a confidence level the rate is at most alpha for this calibration set
        sure = OneClassThreshold(0.01, statistic=statistic, confidence=0.95).fit(cal)
        assert sure.threshold_ > rule.threshold_
        assert rate(sure.predict(fresh)).value <= 0.01 + 3 * se


def test_one_class_needs_enough_windows_and_centred_energies():
    with pytest.raises(ParameterError, match="at least 999"):
        OneClassThreshold(0.001).fit(np.c_[np.ones(100), np.ones(100), np.ones(100)])
    with pytest.raises(ParameterError, match="centred input energy"):
        OneClassThreshold(statistic="normalised").fit(np.ones((200, 3)))
    with pytest.raises(ParameterError, match="'statistic'"):
        OneClassThreshold(statistic="median").fit(np.ones((200, 3)))
    with pytest.raises(NotFittedError):
        _ = OneClassThreshold().threshold_
