"""The order search (na, nb, nk, n_du by free-run validation error), as FitResult records it."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.excitation import band_limited_uniform
from valvewatch.model import FitResult, NarxPredictor, select_orders


def _system(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """y[k] = 0.7 y[k-1] + 0.3 tanh(3 (u[k] - 0.5)) / 2 + 0.15: no input delay (nk = 0)."""
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = np.empty(n)
    y[0] = 0.5
    for k in range(1, n):
        y[k] = 0.7 * y[k - 1] + 0.3 * (0.5 + 0.5 * np.tanh(3 * (u[k] - 0.5)))
    return u, y + 0.001 * g.standard_normal(n)


GRID = {"na": (1, 2), "nb": (1, 2), "nk": (0, 1), "n_du": (0,)}


def test_search_finds_the_delay_and_small_orders() -> None:
    u, y = _system(1200, 1)
    orders, trials = select_orders(u, y, candidates=GRID, rng=np.random.default_rng(0))
    assert len(trials) == 8
    # the delay is found; among the orders without it, the cheap fits (one start each) tell
    # the true (1, 1) from (2, 1) and (1, 2), which hold it with a lag to spare, only to the
    # percent, so any of the three may win, never the largest
    assert (orders.nk, orders.n_du) == (0, 0)
    assert (orders.na, orders.nb) in {(1, 1), (2, 1), (1, 2)}
    err = {t.orders: t.validation_nrmse for t in trials}
    assert err[(orders.na, orders.nb, 0, 0)] <= 1.05 * err[(1, 1, 0, 0)]
    # without u[k] (nk = 1) the model cannot see what drives y[k]
    assert err[(1, 1, 1, 0)] > 3 * err[(1, 1, 0, 0)]


def test_fixed_orders_are_not_searched() -> None:
    u, y = _system(800, 2)
    orders, trials = select_orders(u, y, na=2, nk=0, candidates=GRID, rng=np.random.default_rng(0))
    assert {t.na for t in trials} == {2} and {t.nk for t in trials} == {0}
    assert len(trials) == 2 and orders.na == 2 and orders.nk == 0


def test_search_uses_only_the_given_data_and_rng() -> None:
    u, y = _system(800, 3)
    a = select_orders(u, y, candidates=GRID, rng=np.random.default_rng(5))
    b = select_orders(u, y, candidates=GRID, rng=np.random.default_rng(5))
    assert a[0] == b[0]
    assert [t.validation_nrmse for t in a[1]] == [t.validation_nrmse for t in b[1]]


def test_estimator_with_auto_orders_records_the_search() -> None:
    u, y = _system(1000, 4)
    m = NarxPredictor(
        na="auto", nb=1, nk="auto", n_du=0, n_sigmoids=2, n_starts=1, max_iter=20,
        selection="nrmse", analysis=False, rng=0,
    ).fit(u, y)  # fmt: skip
    fr = m.fit_result_
    assert fr is not None and len(fr.order_search) == 4
    best = min(fr.order_search, key=lambda t: t.validation_nrmse)
    assert m.orders_.nk == 0 and best.nk == 0
    again = FitResult.from_dict(fr.to_dict(), fr.cv_curve)
    assert again is not None and again.order_search == fr.order_search


def test_bad_order_word_is_refused() -> None:
    u, y = _system(300, 5)
    with pytest.raises(ValueError, match="'na' parameter"):
        NarxPredictor(na="best").fit(u, y)


def _fitted_sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The training samples of every Jacobian evaluation from now on (one per LM step)."""
    from valvewatch.model._output_error import OutputError

    seen: list[int] = []
    real_call = OutputError.__call__

    def spy(self, theta, jac):  # type: ignore[no-untyped-def]
        if jac:
            seen.append(self.records.n_samples)
        return real_call(self, theta, jac)

    monkeypatch.setattr(OutputError, "__call__", spy)
    return seen


def test_the_search_fits_on_at_most_max_fit_samples(monkeypatch: pytest.MonkeyPatch) -> None:
    u, y = _system(2400, 2)
    seen = _fitted_sizes(monkeypatch)
    orders, trials = select_orders(
        u, y, candidates=GRID, rng=np.random.default_rng(0), max_fit_samples=1000
    )
    assert len(trials) == 8 and orders.nk == 0  # u[k] drives y[k]
    assert seen and max(seen) <= 1000  # 1800 training samples offered, 1000 fitted
    seen.clear()
    select_orders(u, y, candidates=GRID, rng=np.random.default_rng(0))
    assert max(seen) > 1000  # without the bound every training sample is fitted


def test_the_estimator_bounds_its_search_by_its_max_fit_samples(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    u, y = _system(2400, 4)
    seen = _fitted_sizes(monkeypatch)
    NarxPredictor(
        na="auto", nb=1, nk="auto", n_du=0, n_sigmoids=2, n_starts=1, max_iter=5,
        selection="nrmse", analysis=False, max_fit_samples=1000, rng=0,
    ).fit(u, y)  # fmt: skip
    assert seen and max(seen) <= 1000


def test_a_record_within_the_bound_is_searched_exactly_as_without_it() -> None:
    u, y = _system(1200, 1)  # 900 training samples
    free = select_orders(u, y, candidates=GRID, rng=np.random.default_rng(0))
    bounded = select_orders(
        u, y, candidates=GRID, rng=np.random.default_rng(0), max_fit_samples=900
    )
    assert bounded[0] == free[0]
    assert [t.validation_nrmse for t in bounded[1]] == [t.validation_nrmse for t in free[1]]
