"""The normal equations' kernel: the same sums, bit for bit, however they are grouped
(four products at a time, in chunks of samples)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.training._kernels import _dot, normal_equations


@pytest.mark.parametrize(
    ("n", "m"), [(1, 5), (3, 8), (4, 17), (7, 64), (13, 203), (9, 1003), (6, 512)]
)
def test_normal_equations_are_the_dot_products_one_by_one(n: int, m: int) -> None:
    g0 = np.random.default_rng(n * 1000 + m)
    jac_t = np.ascontiguousarray(g0.normal(size=(n, m)) * 10.0 ** g0.integers(-6, 6, (n, 1)))
    r = g0.normal(size=m)
    want = np.array([[_dot(jac_t[i], jac_t[j]) for j in range(n)] for i in range(n)])
    for jac in (np.ascontiguousarray(jac_t.T), jac_t.T):  # the Jacobian (m, n), any layout
        h, g = np.full((n, n), np.nan), np.full(n, np.nan)
        normal_equations(jac, r, h, g)
        assert np.array_equal(h, want)  # bit for bit: the fits do not change
        assert np.array_equal(g, [_dot(jac_t[i], r) for i in range(n)])
    # and they are the products: a sum in another order differs only by rounding
    assert np.allclose(h, jac_t @ jac_t.T, rtol=1e-12, atol=0.0)
