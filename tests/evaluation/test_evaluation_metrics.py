"""Wilson intervals and ROC curves against known answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.evaluation import rate, roc_curve, wilson_interval


def test_wilson_interval_known_values():
    # textbook values (Newcombe 1998; Agresti & Coull 1998)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(99, 100) == pytest.approx((0.9455, 0.9982), abs=1e-4)
    lo99, hi99 = wilson_interval(5, 10, confidence=0.99)
    assert lo99 < 0.2366 and hi99 > 0.7634


def test_wilson_interval_equals_newcombes_published_bounds():
    # Newcombe (1998), "Two-sided confidence intervals for the single proportion",
    # Stat. Med. 17:857, Table I, method 3 (score interval without continuity correction)
    published = {
        (81, 263): (0.2553, 0.3662),
        (15, 148): (0.0624, 0.1605),
        (0, 20): (0.0, 0.1611),
        (1, 29): (0.0061, 0.1718),
    }
    for (k, n), bounds in published.items():
        assert wilson_interval(k, n) == pytest.approx(bounds, abs=5e-5), (k, n)


@given(n=st.integers(1, 5000), data=st.data())
def test_wilson_bounds_are_where_the_score_statistic_equals_z(n, data):
    # the Wilson bounds are the proportions p at which |k/n - p| / sqrt(p (1 - p) / n)
    # equals z = 1.959964 (the 97.5 % normal quantile); and the interval of n - k
    # successes is the mirror image of that of k
    k = data.draw(st.integers(0, n))
    lo, hi = wilson_interval(k, n)
    z = 1.959963984540054
    for p in (lo, hi):
        if 0 < p < 1:
            assert abs(k / n - p) / np.sqrt(p * (1 - p) / n) == pytest.approx(z, rel=1e-7)
    mlo, mhi = wilson_interval(n - k, n)
    assert (lo, hi) == pytest.approx((1 - mhi, 1 - mlo), abs=1e-12)
    assert (lo == 0.0) == (k == 0) and (hi == 1.0) == (k == n)


def test_wilson_interval_covers_at_its_level():
    g = np.random.default_rng(0)
    p, n = 0.01, 2000
    ks = g.binomial(n, p, size=4000)
    cover = np.mean([lo <= p <= hi for lo, hi in (wilson_interval(int(k), n) for k in ks)])
    assert 0.93 <= cover <= 0.97


def test_wilson_interval_errors():
    with pytest.raises(ParameterError, match="'n'"):
        wilson_interval(0, 0)
    with pytest.raises(ParameterError, match="'successes'"):
        wilson_interval(11, 10)


def test_rate():
    r = rate([True, False, True, True])
    assert (r.successes, r.n, r.value) == (3, 4, 0.75)
    # Wilson 95 % for 3 of 4: (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)
    assert (r.low, r.high) == pytest.approx((0.30064, 0.95441), abs=1e-5)
    assert r.percent() == "75.0 % (30.1-95.4)"


def test_roc_curve_known_cases():
    perfect = roc_curve([1, 2, 3], [4, 5])
    assert perfect.auc == pytest.approx(1.0)
    assert perfect.false_alarm_rate[0] == 0 and perfect.detection_rate[-1] == 1
    worst = roc_curve([4, 5], [1, 2, 3])
    assert worst.auc == pytest.approx(0.0)
    g = np.random.default_rng(1)
    same = roc_curve(g.normal(size=3000), g.normal(size=3000))
    assert same.auc == pytest.approx(0.5, abs=0.03)
    # AUC = P(faulty score > healthy score) for a shift of one standard deviation
    shift = roc_curve(g.normal(size=4000), g.normal(1.0, 1.0, size=4000))
    assert shift.auc == pytest.approx(0.760, abs=0.02)
    assert np.all(np.diff(shift.false_alarm_rate) >= 0)
    with pytest.raises(ParameterError):
        roc_curve([], [1.0])
