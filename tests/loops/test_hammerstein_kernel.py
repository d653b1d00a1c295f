"""The Hammerstein grid's fast form finds what the sample-by-sample form finds."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.loops._hammerstein_kernel import (
    CROSS_LAGS,
    _cross,
    _lag,
    _lags,
    _position,
    _sse_static,
    hammerstein_grid,
    hammerstein_grid_reference,
    op_corners,
)

_JUMPS = np.array([0.0, 0.5, 1.0])
_OFFSETS = np.array([0.0, -0.9, 0.9])
_POLES = np.array([0.0, 0.5, 0.9, 0.98])


def _loop(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    op = 50.0 + 5.0 * np.sin(2 * np.pi * np.arange(n) / rng.uniform(20, 80))
    op += np.cumsum(rng.normal(0.0, 0.2, n))
    mv = _position(*op_corners(op), 2.0, 1.0, op[0])
    y = np.empty(n)
    _lag(mv, 0.8, 3, y)
    return op, 1.5 * y + rng.normal(0.0, 0.3, n)


def test_the_products_of_every_dead_time_are_the_dot_products() -> None:
    rng = np.random.default_rng(1)
    for n in (5, 11, 12, 200):
        y, pv = rng.normal(size=n), rng.normal(size=n)
        out = np.empty(CROSS_LAGS + 1)
        _cross(y, pv, out)
        want = [y[: n - d] @ pv[d:] if d < n else 0.0 for d in range(CROSS_LAGS + 1)]
        np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12)


def test_the_lags_of_every_pole_are_the_single_lags() -> None:
    x = np.random.default_rng(2).normal(size=300)
    out, sums, squares = np.empty((_POLES.size, 300)), np.empty(_POLES.size), np.empty(_POLES.size)
    _lags(x, _POLES, out, sums, squares)
    for p, a in enumerate(_POLES):
        want = np.empty(300)
        _lag(x, float(a), 0, want)
        np.testing.assert_array_equal(out[p], want)
        np.testing.assert_allclose(sums[p], np.sum(want), rtol=1e-12)
        np.testing.assert_allclose(squares[p], want @ want, rtol=1e-12)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(40, 400),
    max_delay=st.integers(0, 14),
    sign=st.sampled_from([-1.0, 0.0, 1.0]),
)
def test_the_fast_grid_finds_the_reference_grids_least_residuals(
    seed: int, n: int, max_delay: int, sign: float
) -> None:
    op, pv = _loop(seed, n)
    sizes = np.r_[0.0, np.geomspace(0.1, 8.0, 6)]
    delays = np.arange(0, max_delay + 1, dtype=np.int64)
    args = (op, pv, sizes, _JUMPS, _OFFSETS, _POLES, delays, sign)
    best, arg = hammerstein_grid(*args)
    ref, ref_arg = hammerstein_grid_reference(*args)
    sst = float(np.sum((pv - pv.mean()) ** 2))
    np.testing.assert_allclose(best, ref, rtol=1e-9, atol=1e-9 * sst)
    # the arguments found give that residual (a tie may pick another point of the grid)
    sp, spp = float(pv.sum()), float(pv @ pv)
    for i, s in enumerate(sizes):
        j, off, a, d, _ = arg[i]
        mv = _position(*op_corners(op), float(s), float(j), op[0] + off * 0.5 * (s + j))
        y = np.empty(n)
        _lag(mv, float(a), 0, y)
        e, g = _sse_static(y, int(d), pv, sp, spp)
        if g * sign < 0:
            e = spp - sp * sp / n
        assert abs(e - ref[i]) <= 1e-9 * sst + 1e-9
        assert ref_arg[i, 3] <= max_delay and d <= max_delay


def test_the_corners_of_a_sampled_triangle_are_put_back_between_its_samples() -> None:
    # a triangle of period 10.5 samples, sampled off its corners: each corner lies
    # between two samples, beyond both, and is found where its two sides meet
    period, n = 10.5, 200
    k = np.arange(n, dtype=np.float64)
    tri = lambda x: 4.0 * np.abs(((x / period + 0.13) % 1.0) - 0.5) - 1.0  # noqa: E731
    op = 50.0 + 5.0 * tri(k)
    fine, at = op_corners(op)
    np.testing.assert_array_equal(fine[at], op)  # the samples, in order
    extra = np.setdiff1d(np.arange(fine.size), at)
    assert extra.size >= 2 * (n // period) - 2
    # the corners put back are the triangle's extremes, 45 and 55
    np.testing.assert_allclose(np.sort(np.abs(fine[extra] - 50.0)), 5.0, atol=1e-9)
    # a valve with a band wider than the sampled swing but narrower than the true one
    # slips only when the corners are there
    swing = float(np.ptp(op))
    assert swing < 10.0
    s = 0.5 * (swing + 10.0)
    moved = _position(fine, at, s, 0.0, op[0])
    assert np.ptp(moved[20:]) > 0.1
    plain = _position(op, np.arange(n, dtype=np.int64), s, 0.0, op[0])
    assert np.ptp(plain[20:]) < 1e-9
    # a straight ramp has no corner
    ramp = np.linspace(0.0, 10.0, 50)
    fine, at = op_corners(ramp)
    np.testing.assert_array_equal(fine, ramp)
