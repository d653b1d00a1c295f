"""Levenberg-Marquardt: known answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.training import levenberg_marquardt


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), m=st.integers(5, 60), n=st.integers(1, 5))
def test_lm_equals_lstsq_on_linear_problem(seed: int, m: int, n: int) -> None:
    g = np.random.default_rng(seed)
    a = g.normal(size=(m, n))
    b = g.normal(size=m)

    def fun(x: np.ndarray, jac: bool) -> tuple[np.ndarray, np.ndarray]:
        return a @ x - b, a

    res = levenberg_marquardt(fun, np.zeros(n), max_iter=200, ftol=1e-15)
    ref = np.linalg.lstsq(a, b, rcond=None)[0]
    np.testing.assert_allclose(res.x, ref, rtol=1e-6, atol=1e-8)
    assert res.cost == pytest.approx(0.5 * float(np.sum((a @ ref - b) ** 2)), rel=1e-9, abs=1e-14)


def test_lm_solves_rosenbrock() -> None:
    def fun(x: np.ndarray, jac: bool) -> tuple[np.ndarray, np.ndarray]:
        r = np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]])
        j = np.array([[-20 * x[0], 10.0], [-1.0, 0.0]])
        return r, j

    res = levenberg_marquardt(fun, np.array([-1.2, 1.0]), max_iter=500)
    np.testing.assert_allclose(res.x, [1.0, 1.0], atol=1e-6)
    assert res.success


def test_lm_never_increases_cost_and_refuses_nan_steps() -> None:
    costs = []

    def fun(x: np.ndarray, jac: bool) -> tuple[np.ndarray, np.ndarray]:
        r = np.array([np.log(x[0]) if x[0] > 0 else np.nan, x[0] - 3.0])
        j = np.array([[1 / x[0] if x[0] > 0 else 0.0], [1.0]])
        costs.append(0.5 * float(np.nansum(r**2)) if np.all(np.isfinite(r)) else np.inf)
        return r, j

    res = levenberg_marquardt(fun, np.array([0.05]), max_iter=100, mu0=1e-6)
    assert np.isfinite(res.cost)
    assert res.x[0] > 0
    assert res.cost <= costs[0]


def test_lm_checks_max_iter() -> None:
    with pytest.raises(ParameterError, match="max_iter"):
        levenberg_marquardt(lambda x, j: (x, np.eye(1)), np.zeros(1), max_iter=0)


def test_the_solves_run_on_one_blas_thread_and_the_limit_is_lifted_after():
    threadpoolctl = pytest.importorskip("threadpoolctl")

    def blas_threads() -> list[int]:
        """Threads of the BLAS that numpy.linalg uses (the library numpy ships or links)."""
        info = threadpoolctl.threadpool_info()
        return [
            lib["num_threads"]
            for lib in info
            if lib["user_api"] == "blas" and "numpy" in lib["filepath"]
        ]

    before = blas_threads()
    if not before:
        pytest.skip("numpy's BLAS is not visible to threadpoolctl")
    seen: list[list[int]] = []
    a = np.random.default_rng(0).standard_normal((200, 120))
    b = a @ np.linspace(-1, 1, 120)

    def fun(x, jac):
        seen.append(blas_threads())
        return a @ x - b, a

    res = levenberg_marquardt(fun, np.zeros(120), max_iter=5)
    assert np.allclose(res.x, np.linspace(-1, 1, 120), atol=1e-6)  # 120 unknowns: a real solve
    assert seen and all(t == [1] * len(before) for t in seen)
    assert blas_threads() == before
