"""The analytic Jacobian through the recurrence equals finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.excitation import band_limited_uniform
from valvewatch.model import Orders, OutputError, Scaling
from valvewatch.model._network import n_params
from valvewatch.model._records import as_records


def _problem(orders: Orders, n_sig: int, seed: int = 0, free: bool = True, alpha: float = 0.0):
    g = np.random.default_rng(seed)
    u = [band_limited_uniform(120, rng=g), band_limited_uniform(90, rng=g)]
    y = [0.5 + 0.3 * np.sin(np.arange(a.size) / 7.0) + 0.01 * g.normal(size=a.size) for a in u]
    rec = as_records(u, y, orders)
    d = orders.n_regressors
    sc = Scaling(np.full(d, 0.5), np.full(d, 0.3), -5.0, 5.0)
    theta = g.normal(scale=0.2, size=n_params(d, n_sig))
    theta[0] = 0.0
    theta[1 + d - orders.na : 1 + d] = 0.15 / orders.na  # contracting output feedback (0.5)
    return OutputError(rec, orders, sc, n_sig, free_run=free, alpha=alpha), theta


@pytest.mark.parametrize(
    ("orders", "n_sig", "free", "alpha"),
    [
        (Orders(1, 1, 1, 0), 3, True, 0.0),
        (Orders(2, 3, 1, 1), 4, True, 0.0),
        (Orders(3, 2, 0, 2), 2, True, 1e-3),
        (Orders(2, 2, 1, 0), 5, False, 0.0),
        (Orders(1, 1, 1, 0), 0, True, 0.0),
    ],
)
def test_jacobian_equals_central_differences(
    orders: Orders, n_sig: int, free: bool, alpha: float
) -> None:
    obj, theta = _problem(orders, n_sig, free=free, alpha=alpha)
    yhat = obj.predict(theta)
    assert np.all(np.abs(yhat) < 5.0)  # away from the clip, where the derivative jumps
    _, jac = obj(theta, True)
    jac = jac.copy()
    num = np.empty_like(jac)
    h = 1e-6
    for p in range(theta.size):
        tp, tm = theta.copy(), theta.copy()
        tp[p] += h
        tm[p] -= h
        num[:, p] = (obj(tp, False)[0] - obj(tm, False)[0]) / (2 * h)
    np.testing.assert_allclose(jac, num, rtol=1e-5, atol=1e-7)
    # the recurrence really carries sensitivity forward (not only the local derivative)
    if free:
        local, _ = _problem(orders, n_sig, free=False, alpha=alpha)
        assert not np.allclose(local(theta, True)[1], jac)


def test_segments_restart_the_recurrence() -> None:
    obj, theta = _problem(Orders(1, 1, 1, 0), 2)
    yhat = obj.predict(theta).copy()
    rec = obj.records
    for a in rec.starts:
        assert yhat[a] == rec.y[a]  # each segment starts from its own measured state
