"""Excitation signals: ranges, distributions, band limits, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from valvewatch import ParameterError
from valvewatch.excitation import band_limited_uniform, filtered_uniform, multilevel, ramp, steps


def _runs(x):
    change = np.flatnonzero(np.diff(x) != 0) + 1
    edges = np.r_[0, change, x.size]
    return np.diff(edges)


def test_band_limited_uniform_levels_are_uniform_and_held():
    u = band_limited_uniform(200_000, min_hold=5, max_hold=30, rng=1)
    assert u.shape == (200_000,)
    assert u.min() >= 0 and u.max() < 1
    runs = _runs(u)[:-1]  # the last hold is cut by n
    assert runs.min() >= 5 and runs.max() <= 30
    levels = u[np.r_[0, np.cumsum(runs)[:-1]]]
    assert stats.kstest(levels, "uniform").pvalue > 1e-3


def test_range_and_reproducibility():
    a = band_limited_uniform(1000, low=0.2, high=0.6, rng=np.random.default_rng(4))
    b = band_limited_uniform(1000, low=0.2, high=0.6, rng=4)
    np.testing.assert_array_equal(a, b)
    assert a.min() >= 0.2 and a.max() < 0.6
    assert not np.array_equal(a, band_limited_uniform(1000, low=0.2, high=0.6, rng=5))


def test_filtered_uniform_is_uniform_and_low_pass():
    n = 100_000
    u = filtered_uniform(n, cutoff=0.1, rng=2)
    assert u.min() >= 0 and u.max() <= 1
    assert stats.kstest(u, "uniform").statistic < 0.05
    spec = np.abs(np.fft.rfft(u - u.mean())) ** 2
    f = np.fft.rfftfreq(n)  # cycles per sample; Nyquist = 0.5
    passband = spec[(f > 0) & (f < 0.05 * 0.5)].mean()
    stopband = spec[f > 0.4 * 0.5].mean()
    assert stopband < 1e-3 * passband


def test_multilevel_changes_level_every_hold():
    u = multilevel(5000, n_levels=4, low=0.1, high=0.9, min_hold=10, max_hold=20, rng=3)
    assert set(np.round(np.unique(u), 12)) <= set(np.round(np.linspace(0.1, 0.9, 4), 12))
    runs = _runs(u)[:-1]
    assert runs.min() >= 10 and runs.max() <= 20


def test_steps_and_ramp():
    np.testing.assert_array_equal(steps(5, [0.1, 0.9], hold=2), [0.1, 0.1, 0.9, 0.9, 0.9])
    r = ramp(11, 0.0, 1.0)
    assert r[0] == 0 and r[-1] == 1 and np.allclose(np.diff(r), 0.1)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: band_limited_uniform(0), "'n'"),
        (lambda: band_limited_uniform(10, low=1, high=0), "'low'"),
        (lambda: band_limited_uniform(10, min_hold=5, max_hold=2), "min_hold"),
        (lambda: filtered_uniform(10, cutoff=1.5), "cutoff"),
        (lambda: multilevel(10, n_levels=1), "n_levels"),
        (lambda: steps(10, []), "levels"),
        (lambda: band_limited_uniform(10, rng="x"), "rng"),
    ],
)
def test_bad_parameters_are_named(call, name):
    with pytest.raises(ParameterError, match=name):
        call()


def test_excitation_signal_is_the_named_generator_with_its_holds() -> None:
    from valvewatch.excitation import EXCITATIONS, excitation_signal

    assert EXCITATIONS == ("band-limited", "filtered", "multilevel")
    np.testing.assert_array_equal(
        excitation_signal("band-limited", 500, min_hold=3, max_hold=9, rng=4),
        band_limited_uniform(500, min_hold=3, max_hold=9, rng=4),
    )
    np.testing.assert_array_equal(
        excitation_signal("filtered", 500, min_hold=5, max_hold=35, rng=4),
        filtered_uniform(500, cutoff=0.05, rng=4),
    )
    np.testing.assert_array_equal(
        excitation_signal("multilevel", 500, rng=4),
        multilevel(500, min_hold=5, max_hold=30, rng=4),
    )
    with pytest.raises(ParameterError, match="'kind' parameter"):
        excitation_signal("white", 10)
