"""Thornhill's oscillation test and the shared-oscillation check, on signals with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.loops import oscillation, psci, shared_oscillations

K = np.arange(1500)


@settings(max_examples=25, deadline=None)
@given(period=st.floats(15.0, 150.0), dt=st.sampled_from([1.0, 10.0]), seed=st.integers(0, 99))
def test_a_noisy_sine_is_a_regular_oscillation_of_its_period(period, dt, seed):
    g = np.random.default_rng(seed)
    x = np.sin(2 * np.pi * K / period + g.uniform(0, 6)) + 0.2 * g.normal(size=K.size)
    o = oscillation(x, dt)
    assert o.present
    assert o.period_s == pytest.approx(period * dt, rel=0.05)
    assert o.regularity > 1.0
    assert o.amplitude == pytest.approx(1.0, rel=0.15)


def test_a_square_wave_oscillates_too():
    x = np.sign(np.sin(2 * np.pi * K / 60.0))
    o = oscillation(x + 1.0 + 0.001 * K, 10.0)  # an offset and a drift do not matter
    assert o.present and o.period_s == pytest.approx(600.0, rel=0.03)


@pytest.mark.parametrize("seed", range(5))
def test_white_noise_and_a_random_walk_do_not(seed):
    g = np.random.default_rng(seed)
    assert not oscillation(g.normal(size=K.size), 1.0).present
    assert not oscillation(np.cumsum(g.normal(size=K.size)), 1.0).present


def test_a_record_shorter_than_three_periods_has_no_regularity():
    o = oscillation(np.sin(2 * np.pi * K[:400] / 200.0), 1.0)
    assert o.regularity is None and not o.present


def test_a_constant_signal_does_not_oscillate():
    o = oscillation(np.full(500, 3.0), 1.0)
    assert not o.present and o.period_s is None and o.amplitude == 0.0


def test_the_power_spectral_correlation_index():
    g = np.random.default_rng(1)
    a = np.sin(2 * np.pi * K / 50) + 0.1 * g.normal(size=K.size)
    b = 2 * np.sin(2 * np.pi * K / 50 + 1.0) + 0.1 * g.normal(size=K.size)
    c = np.sin(2 * np.pi * K / 13) + 0.1 * g.normal(size=K.size)
    assert psci(a, 1.0, a, 1.0) == pytest.approx(1.0)
    assert psci(a, 1.0, b, 1.0) > 0.9
    assert psci(a, 1.0, c, 1.0) < 0.2
    # the same oscillation recorded at 1 s and at 2 s is still the same spectrum
    assert psci(a, 1.0, b[::2], 2.0) > 0.8


def test_loops_that_share_an_oscillation_are_found():
    g = np.random.default_rng(2)
    common = np.sin(2 * np.pi * K / 80)
    xs = [
        common + 0.2 * g.normal(size=K.size),
        0.5 * np.roll(common, 7) + 0.1 * g.normal(size=K.size),
        np.sin(2 * np.pi * K / 31) + 0.2 * g.normal(size=K.size),
        g.normal(size=K.size),
    ]
    sigs = [(x, 1.0, oscillation(x, 1.0)) for x in xs]
    shared = shared_oscillations(sigs)
    assert [j for j, _ in shared[0]] == [1]
    assert [j for j, _ in shared[1]] == [0]
    assert shared[2] == [] and shared[3] == []


def test_shared_oscillations_index_is_psci_of_each_pair():
    # each loop's spectrum is computed once for all its pairs: the same index as psci's
    g = np.random.default_rng(3)
    xs = [np.sin(2 * np.pi * K / 80 + p) + 0.3 * g.normal(size=K.size) for p in (0, 1, 2)]
    sigs = [(x, 1.0, oscillation(x, 1.0)) for x in xs]
    shared = shared_oscillations(sigs)
    assert all(len(s) == 2 for s in shared)
    for i, pairs in enumerate(shared):
        for j, index in pairs:
            assert index == psci(xs[i], 1.0, xs[j], 1.0)
