"""Window energies: closed forms, sliding equals brute force, properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from valvewatch import ParameterError
from valvewatch.detection import record_energies, window_bounds, window_energies
from valvewatch.detection._energies import one_window_energies


def test_window_bounds_consecutive_and_sliding():
    assert window_bounds(10, 4).tolist() == [[0, 4], [4, 8]]
    assert window_bounds(10, 4, step=3).tolist() == [[0, 4], [3, 7], [6, 10]]
    assert window_bounds(3, 4).shape == (0, 2)
    assert window_bounds(160 * 5 + 7).shape == (5, 2)  # default 160 samples
    with pytest.raises(ParameterError, match="'window'"):
        window_bounds(10, 1)
    with pytest.raises(ParameterError, match="'step'"):
        window_bounds(10, 4, step=0)


def test_energies_of_known_signals_equal_their_closed_form():
    n, c, amp, period = 160, 0.3, 0.25, 16  # 10 whole periods per window
    k = np.arange(2 * n)
    u = np.full(2 * n, c)
    y = 0.5 + amp * np.sin(2 * np.pi * k / period)
    r = (k % n).astype(float)  # a ramp 0..n-1 in every window
    e = window_energies(u, y, r, window=n)
    np.testing.assert_allclose(e.input, n * c**2, rtol=1e-13)
    np.testing.assert_allclose(e.input_centred, 0.0, atol=1e-12)
    # sum (0.5 + a sin)^2 over whole periods = n (0.25 + a^2 / 2)
    np.testing.assert_allclose(e.output, n * (0.25 + amp**2 / 2), rtol=1e-12)
    np.testing.assert_allclose(e.output_centred, n * amp**2 / 2, rtol=1e-12)
    np.testing.assert_allclose(e.residual, (n - 1) * n * (2 * n - 1) / 6, rtol=1e-13)
    assert e.start.tolist() == [0, n] and e.end.tolist() == [n, 2 * n]
    assert e.features().shape == (2, 3)


@settings(max_examples=40, deadline=None)
@given(
    x=arrays(np.float64, st.integers(5, 80), elements=st.floats(-2, 2)),
    window=st.integers(2, 5),
    step=st.integers(1, 6),
)
def test_sliding_energies_equal_brute_force_and_are_non_negative(x, window, step):
    e = window_energies(x, x[::-1].copy(), x * 0.5, window=window, step=step)
    for i, (a, b) in enumerate(window_bounds(x.size, window, step)):
        w = x[a:b]
        assert e.input[i] == pytest.approx(np.sum(w**2), rel=1e-12, abs=1e-12)
        assert e.input_centred[i] == pytest.approx(np.sum((w - w.mean()) ** 2), abs=1e-10)
        assert e.residual[i] == pytest.approx(0.25 * np.sum(w**2), rel=1e-12, abs=1e-12)
    for f in ("input", "output", "residual", "input_centred", "output_centred"):
        assert np.all(getattr(e, f) >= -1e-12)


def test_record_energies_equal_one_window_per_record():
    rng = np.random.default_rng(1)
    u, y, r = rng.uniform(size=(3, 4, 50))
    batch = record_energies(u, y, r)
    for i in range(4):
        one = window_energies(u[i], y[i], r[i], window=50)
        assert batch.input[i] == pytest.approx(one.input[0])
        assert batch.output_centred[i] == pytest.approx(one.output_centred[0])
        assert batch.residual[i] == pytest.approx(one.residual[0])
    assert batch.take(np.array([True, False, True, False])).input.size == 2


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 400),
    scale=st.sampled_from([1e-4, 1.0, 1e3]),
    offset=st.sampled_from([0.0, 0.5, -7.0]),
    seed=st.integers(0, 2**32 - 1),
)
def test_one_window_energies_are_record_energies_to_the_bit(n, scale, offset, seed):
    # the streaming detector's lean path must give the batch path's numbers exactly,
    # or a live verdict could differ from the file's on a window at the threshold
    u, y, r = offset + scale * np.random.default_rng(seed).standard_normal((3, n))
    one = one_window_energies(u, y, r)
    ref = record_energies(u[None], y[None], r[None])
    for f in ("start", "end", "input", "output", "residual", "input_centred", "output_centred"):
        np.testing.assert_array_equal(getattr(one, f), getattr(ref, f), err_msg=f)
    assert one.start.dtype == ref.start.dtype and one.input.shape == (1,)


def test_window_energies_refuse_mismatched_signals():
    with pytest.raises(ParameterError, match="equal lengths"):
        window_energies(np.zeros(10), np.zeros(9), np.zeros(10), window=4)
