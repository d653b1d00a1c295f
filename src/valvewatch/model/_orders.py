"""The order search: ``na``, ``nb``, ``nk`` and ``n_du`` chosen by the free-run validation error.

:func:`select_orders` fits, for every combination of the candidate orders, a
cheap network (few sigmoid units, one start, few Levenberg-Marquardt steps)
on the training records and scores its free-run NRMSE on the validation
records; the combination with the lowest error is chosen (on a tie within
``tol``, the one with fewer regressors). The caller then fits the chosen
orders in full. :meth:`NarxPredictor.fit` runs it for every order given as
``"auto"``, on its own training and validation records (never on test data).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._errors import ParameterError
from ._fit import FitSettings, final_fits, prepare
from ._network import Orders
from ._records import n_extra_of
from ._result import OrderTrial

__all__ = ["ORDER_CANDIDATES", "OrderSearch", "choose_orders", "select_orders", "with_extra"]

#: The candidates of each order searched when it is ``"auto"`` (2 x 4 x 2 x 2 = 32).
ORDER_CANDIDATES: Mapping[str, tuple[int, ...]] = {
    "na": (1, 2),
    "nb": (1, 2, 3, 4),
    "nk": (0, 1),
    "n_du": (0, 1),
}

OrderSearch = tuple[Orders, tuple[OrderTrial, ...]]


def with_extra(orders: Orders, n_extra: int, extra_nb: int | str = 1) -> Orders:
    """``orders`` with ``n_extra`` extra inputs, each at the input's delay.

    Every extra input takes the input's delay ``nk`` and ``extra_nb`` lags
    (``"same"``: the input's ``nb``), so the order search, which varies ``nk`` (and
    ``nb``), varies the extra inputs' lags with them.
    """
    nb = orders.nb if extra_nb == "same" else int(extra_nb)
    return Orders(orders.na, orders.nb, orders.nk, orders.n_du, ((nb, orders.nk),) * n_extra)


def select_orders(
    u: ArrayLike | Sequence[ArrayLike],
    y: ArrayLike | Sequence[ArrayLike],
    u_val: ArrayLike | Sequence[ArrayLike] | None = None,
    y_val: ArrayLike | Sequence[ArrayLike] | None = None,
    *,
    na: int | str = "auto",
    nb: int | str = "auto",
    nk: int | str = "auto",
    n_du: int | str = "auto",
    candidates: Mapping[str, Sequence[int]] = ORDER_CANDIDATES,
    n_sigmoids: int = 4,
    max_iter: int = 30,
    prefit_iter: int = 20,
    val_fraction: float = 0.25,
    tol: float = 0.005,
    rng: np.random.Generator | None = None,
    progress: Callable[[str], None] | None = None,
    extra_nb: int | str = 1,
    max_fit_samples: int | None = None,
) -> OrderSearch:
    """Choose the orders by the free-run validation NRMSE of a cheap fit of each candidate.

    Parameters
    ----------
    u, y, u_val, y_val
        As for :meth:`NarxPredictor.fit` (normalised 0..1; without ``u_val,
        y_val`` the last ``val_fraction`` of the samples is held out).
    na, nb, nk, n_du : int or "auto"
        A fixed order, or ``"auto"`` to search ``candidates[name]``.
    candidates : mapping
        The values searched for each ``"auto"`` order.
    n_sigmoids, max_iter, prefit_iter : int
        The cheap fit of each candidate: sigmoid units, free-run and one-step
        Levenberg-Marquardt steps, from one start.
    tol : float
        Candidates whose error is within this fraction of the best tie; the one
        with the fewest regressors (then the smallest ``max_lag``, then the
        first tried) wins.
    rng : numpy.random.Generator or None
        Initialisations; every candidate starts from its own generator spawned
        from it, so a candidate's error does not depend on the others.
    progress : callable or None
        Receives one line per candidate.
    extra_nb : int or "same"
        Lags of each extra input (see :func:`with_extra`), when ``u`` holds pieces
        (n, 1 + n_extra): the input and its extra inputs.
    max_fit_samples : int or None
        Most training samples each cheap fit takes, as the full fit does (longer
        training records are fitted on the same evenly spaced blocks); None: all
        of them.

    Returns
    -------
    (Orders, tuple of OrderTrial)
        The chosen orders and every candidate with its validation NRMSE and
        time, in the order tried.
    """
    fixed = {"na": na, "nb": nb, "nk": nk, "n_du": n_du}
    axes = []
    for name, v in fixed.items():
        if v == "auto":
            vals = tuple(int(c) for c in candidates[name])
            if not vals:
                raise ParameterError(
                    parameter="candidates",
                    expected=f"at least one candidate for {name!r}",
                    given=candidates,
                    owner="select_orders",
                    shown="none",
                )
            axes.append(vals)
        else:
            axes.append((int(v),))
    combos = list(itertools.product(*axes))
    g = np.random.default_rng() if rng is None else rng
    children = g.spawn(len(combos))
    settings = FitSettings(
        n_starts=1,
        n_average=1,
        max_iter=max_iter,
        sweep_iter=max_iter,
        prefit_iter=prefit_iter,
        stall_tol=0.0,
        alpha=0.0,
        cv_tol=0.05,
        init_along=1.0,
    )
    trials: list[OrderTrial] = []
    n_extra = n_extra_of(u)
    for (a, b, k, d), child in zip(combos, children, strict=True):
        orders = with_extra(Orders(na=a, nb=b, nk=k, n_du=d), n_extra, extra_nb)
        t0 = time.perf_counter()
        p = prepare(
            u, y, u_val, y_val, orders, val_fraction=val_fraction, clip_margin=0.1, alpha=0.0,
            max_fit_samples=max_fit_samples,
        )  # fmt: skip
        ranked = final_fits(p, n_sigmoids, None, child, settings, lambda _line: None)
        err = ranked[0].val_error if np.isfinite(ranked[0].val_error) else float("inf")
        trials.append(OrderTrial(a, b, k, d, float(err), time.perf_counter() - t0))
        if progress is not None:
            progress(
                f"orders na={a} nb={b} nk={k} n_du={d}: validation NRMSE {err:.4f} "
                f"(N = {n_sigmoids}, {max_iter} steps)"
            )
    best = min(t.validation_nrmse for t in trials)

    def orders_of(t: OrderTrial) -> Orders:
        return with_extra(Orders(na=t.na, nb=t.nb, nk=t.nk, n_du=t.n_du), n_extra, extra_nb)

    def size(t: OrderTrial) -> tuple[int, int]:
        o = orders_of(t)
        return (o.n_regressors, o.max_lag)

    tied = [t for t in trials if t.validation_nrmse <= (1 + tol) * best]
    pick = min(tied, key=size)
    return orders_of(pick), tuple(trials)


def choose_orders(
    est: Any,
    u: Any,
    y: Any,
    u_val: Any,
    y_val: Any,
    rng: np.random.Generator,
    report: Callable[[str], None],
) -> tuple[Orders, tuple[OrderTrial, ...]]:
    """The orders ``est`` (a :class:`NarxPredictor` with some orders ``"auto"``) fits with.

    Runs :func:`select_orders` over the candidates its fixed orders leave, reports the
    search and the choice through ``report`` (the estimator's progress), and returns the
    choice with the search.
    """
    orders, search = select_orders(
        u, y, u_val, y_val,
        na=est.na, nb=est.nb, nk=est.nk, n_du=est.n_du,
        val_fraction=float(est.val_fraction),
        rng=rng,
        progress=report,
        extra_nb=est.extra_nb,
        max_fit_samples=int(est.max_fit_samples),
    )  # fmt: skip
    report(
        f"orders chosen: na={orders.na} nb={orders.nb} nk={orders.nk} "
        f"n_du={orders.n_du} (of {len(search)} candidates)"
        + "".join(f"; u{i + 2}: nb={b} nk={k}" for i, (b, k) in enumerate(orders.extra))
    )
    return orders, search
