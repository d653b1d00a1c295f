"""The dashboard's words: the residual limit a rule's threshold sets, reasons, time zones."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from valvewatch._errors import ParameterError
from valvewatch.web import plural, residual_limit_pct, time_zone
from valvewatch.web._words import reason_words, residual_limits_pct, score_words, time_words


def _window(n: int, rms_pct: float) -> float:
    """The residual energy of ``n`` samples whose rms is ``rms_pct`` % of stroke."""
    return n * (rms_pct / 100.0) ** 2


@given(
    n=st.integers(10, 5000),
    rms=st.floats(0.01, 50.0),
    threshold=st.floats(1e-6, 100.0),
)
def test_a_window_at_the_limit_scores_the_threshold(n, rms, threshold):
    # the residual statistic: the score is the residual energy itself
    energy = _window(n, rms)
    limit = residual_limit_pct(energy, energy, threshold, rms)
    assert limit is not None
    assert math.isclose(_window(n, limit), threshold, rel_tol=1e-9)


@given(
    n=st.integers(10, 5000),
    rms=st.floats(0.01, 50.0),
    threshold=st.floats(1e-6, 100.0),
    factor=st.floats(1e-3, 1e3),
)
def test_the_normalised_statistic_scales_the_limit_by_its_factor(n, rms, threshold, factor):
    energy = _window(n, rms)
    limit = residual_limit_pct(energy, energy / factor, threshold, rms, "normalised")
    assert limit is not None
    assert math.isclose(_window(n, limit) / factor, threshold, rel_tol=1e-9)


def test_known_limits():
    # 160 samples at 1 % rms: E_r = 0.016; a threshold of 4 times that is twice the rms
    assert residual_limit_pct(0.016, 0.016, 0.064, 1.0) == pytest.approx(2.0)
    assert residual_limit_pct(0.016, 0.016, 0.004, 1.0) == pytest.approx(0.5)
    # a score that is not the energy (a probability), or another statistic: no limit
    assert residual_limit_pct(0.016, 0.3, 0.5, 1.0) is None
    assert residual_limit_pct(0.016, 0.016, 0.064, 1.0, "probability") is None
    assert residual_limit_pct(None, 0.016, 0.064, 1.0) is None
    assert residual_limit_pct(0.0, 0.0, 0.064, 0.0) is None
    assert residual_limit_pct(float("nan"), 0.016, 0.064, 1.0) is None


def test_the_array_form_agrees_with_the_scalar_one():
    er = np.array([0.016, 0.016, 0.016, np.nan, 0.0])
    sc = np.array([0.016, 0.3, 0.016, 0.016, 0.0])
    thr = np.array([0.064, 0.5, 0.004, 0.064, 0.064])
    rms = np.array([1.0, 1.0, 1.0, 1.0, 0.0])
    got = residual_limits_pct(er, sc, thr, rms)
    want = [residual_limit_pct(*map(float, row)) for row in zip(er, sc, thr, rms, strict=True)]
    for g, w in zip(got, want, strict=True):
        assert (math.isnan(g) and w is None) or g == pytest.approx(w)


def test_the_score_is_said_in_percent_of_stroke_unbroken():
    words = score_words({"residual_rms_pct": 0.73, "residual_limit_pct": 1.5})
    assert words == "residual 0.7\u00a0% of stroke against a limit of 1.5\u00a0%"
    assert score_words(None) == "no window judged yet"


def test_reasons_and_counts_in_the_pages_words():
    assert reason_words("signals stale") == "signals lost"
    assert reason_words("signals missing") == "signals missing"
    assert reason_words("2 of the last 2 windows faulty") == "2 of the last 2 windows faulty"
    assert [plural(n, "alarm") for n in (0, 1, 2)] == ["0 alarms", "1 alarm", "2 alarms"]


def test_times_are_local_beside_utc():
    t = 1_797_336_000.0  # 2026-12-15T12:00:00Z
    assert time_words(t) == "2026-12-15 12:00 UTC"
    assert time_words(t, time_zone("Europe/Warsaw")) == "2026-12-15 13:00 CET (12:00 UTC)"
    assert time_zone(None) is None


@pytest.mark.parametrize("name", ["Mars/Olympus", "../etc/passwd", ""])
def test_a_bad_time_zone_names_the_option(name):
    with pytest.raises(ParameterError, match="timezone"):
        time_zone(name)
