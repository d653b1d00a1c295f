"""The gamma law's tail and quantile in numpy agree with scipy's over the thresholds' shapes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import special

from valvewatch.detection._gamma import gamma_isf, gamma_sf

SHAPES = np.geomspace(0.5, 1e5, 300)


@pytest.mark.parametrize("q", [0.01, 0.05, 0.001, 0.1, 0.5, 0.9, 1e-6])
def test_the_quantile_agrees_with_scipy(q):
    x = gamma_isf(SHAPES, q)
    np.testing.assert_allclose(x, special.gammainccinv(SHAPES, q), rtol=1e-12, atol=0)
    np.testing.assert_allclose(gamma_sf(SHAPES, x), q, rtol=1e-11, atol=0)


@pytest.mark.parametrize("ratio", [0.05, 0.3, 0.9, 0.99, 1.0, 1.01, 1.1, 2.0, 8.0])
def test_the_tail_agrees_with_scipy(ratio):
    x = SHAPES * ratio
    got, ref = gamma_sf(SHAPES, x), special.gammaincc(SHAPES, x)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-14)
    big = ref > 1e-250
    np.testing.assert_allclose(got[big], ref[big], rtol=1e-10)


def test_exact_values_and_the_edges():
    # shape 1 is the exponential law: Q(1, x) = exp(-x), quantile -log(q)
    x = np.array([0.0, 1e-300, 0.5, 1.0, 2.0, 30.0, 700.0])
    np.testing.assert_allclose(gamma_sf(1.0, x), np.exp(-x), rtol=1e-13)
    assert gamma_isf(np.array([1.0]), 0.01)[0] == pytest.approx(-np.log(0.01), rel=1e-14)
    assert gamma_sf(3.0, 0.0)[()] == 1.0 and gamma_sf(3.0, -1.0)[()] == 1.0
    assert gamma_sf([2.0, 5.0], 1e6).tolist() == [0.0, 0.0]
