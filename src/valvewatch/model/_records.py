"""Records as the kernels see them: signals stored end to end with segment bounds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ._network import Orders

__all__ = ["Records", "as_records", "n_extra_of", "regressor_matrix"]


@dataclass(frozen=True, eq=False)
class Records:
    """One or more input/output records, concatenated.

    ``u[starts[s]:stops[s]]`` is segment ``s``; a recurrence never crosses a
    segment bound. ``v`` (n, n_extra) holds the extra measured inputs, aligned
    with ``u`` (n_extra = 0 for a single-input record).
    """

    u: NDArray[np.float64]
    y: NDArray[np.float64]
    starts: NDArray[np.int64]
    stops: NDArray[np.int64]
    v: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0)))

    def __post_init__(self) -> None:
        if self.v.shape == (0, 0):  # the default: no extra inputs
            object.__setattr__(self, "v", np.empty((self.u.size, 0)))
        elif self.v.ndim != 2 or self.v.shape[0] != self.u.size:
            raise ParameterError(
                parameter="v",
                expected=f"extra inputs of shape ({self.u.size}, n_extra), the input's samples",
                given=self.v,
                owner="Records",
                shown=f"shape {self.v.shape}",
            )

    @property
    def n_samples(self) -> int:
        return int(self.u.size)

    def scored(self, lag: int) -> NDArray[np.bool_]:
        """Mask of the samples the model predicts (all but each segment's first ``lag``)."""
        m = np.zeros(self.u.size, dtype=bool)
        for a, b in zip(self.starts, self.stops, strict=True):
            m[a + lag : b] = True
        return m


def n_extra_of(u: ArrayLike | Sequence[ArrayLike]) -> int:
    """Extra inputs in the pieces of ``u``: ``k - 1`` for pieces of shape (n, 1 + k), else 0.

    Inside a fit, a multi-input record is a list of pieces (n, 1 + k) whose first
    column is the input ``u`` and the others the extra inputs.
    """
    if isinstance(u, list | tuple) and u and all(np.ndim(p) == 2 for p in u):
        return int(np.shape(u[0])[1]) - 1
    return 0


def _pieces(
    x: ArrayLike | Sequence[ArrayLike], name: str, columns: int = 0
) -> list[NDArray[np.float64]]:
    if columns:
        arrs = [np.asarray(p, dtype=np.float64) for p in x]  # type: ignore[union-attr]
        if not arrs or any(a.ndim != 2 or a.shape[1] != columns for a in arrs):
            raise ParameterError(
                parameter=name,
                expected=f"a list of arrays of shape (n, {columns}) (the input and its extra "
                "inputs, one array per segment)",
                given=x,
                shown=f"shapes {[a.shape for a in arrs]}",
            )
        return arrs
    if isinstance(x, list | tuple):
        arrs = [np.asarray(p, dtype=np.float64) for p in x]
        if not arrs or any(a.ndim != 1 for a in arrs):
            raise ParameterError(
                parameter=name,
                expected="an array of shape (n,) or (batch, n), or a non-empty list of 1-D "
                "arrays (one per segment)",
                given=x,
                shown=f"a list of shapes {[a.shape for a in arrs]}",
            )
        return arrs
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        return [a]
    if a.ndim == 2:
        return list(a)
    raise ParameterError(
        parameter=name,
        expected="an array of shape (n,) or (batch, n)",
        given=x,
        shown=f"shape {a.shape}",
    )


def as_records(
    u: ArrayLike | Sequence[ArrayLike],
    y: ArrayLike | Sequence[ArrayLike],
    orders: Orders,
    *,
    names: tuple[str, str] = ("u", "y"),
) -> Records:
    """Check and concatenate input/output records for the kernels.

    For a model with extra inputs (``orders.n_extra > 0``) ``u`` is a list of
    pieces (n, 1 + n_extra): the input, then the extra inputs.
    """
    k = orders.n_extra
    up = _pieces(u, names[0], 1 + k if k else 0)
    yp = _pieces(y, names[1])
    if len(up) != len(yp) or any(a.shape[0] != b.size for a, b in zip(up, yp, strict=False)):
        raise ParameterError(
            parameter=names[1],
            expected=f"records of the same shapes as '{names[0]}'",
            given=y,
            shown=f"{[b.shape for b in yp]} for {[a.shape for a in up]}",
        )
    lag = orders.max_lag
    for a, b in zip(up, yp, strict=True):
        if a.shape[0] <= lag + 1:
            raise ParameterError(
                parameter=names[0],
                expected=f"records of more than {lag + 1} samples each for orders {orders}",
                given=u,
                shown=f"a record of {a.shape[0]}",
            )
        for name, r in ((names[0], a), (names[1], b)):
            if not np.all(np.isfinite(r)):
                raise ParameterError(
                    parameter=name,
                    expected="finite numbers",
                    given=r,
                    shown="a record with NaN or infinite values",
                )
    sizes = np.array([a.shape[0] for a in up], dtype=np.int64)
    stops = np.cumsum(sizes)
    starts = stops - sizes
    whole = np.concatenate(up)
    return Records(
        u=np.ascontiguousarray(whole[:, 0] if k else whole),
        y=np.ascontiguousarray(np.concatenate(yp)),
        starts=starts.astype(np.int64),
        stops=stops.astype(np.int64),
        v=np.ascontiguousarray(whole[:, 1:]) if k else np.empty((whole.shape[0], 0)),
    )


def regressor_matrix(
    rec: Records, orders: Orders
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Regressors with measured lagged outputs (one-step) and the targets.

    Returns
    -------
    X : ndarray of shape (n_scored, d)
        Unstandardised regressors in the order of :meth:`Orders.names`.
    t : ndarray of shape (n_scored,)
        The outputs they predict.
    """
    lag = orders.max_lag
    cols_all = []
    targets = []
    for a, b in zip(rec.starts, rec.stops, strict=True):
        u = rec.u[a:b]
        y = rec.y[a:b]
        v = rec.v[a:b]
        k = np.arange(lag, b - a)
        cols = [u[k - orders.nk - j] for j in range(orders.nb)]
        cols += [u[k - orders.nk - j] - u[k - orders.nk - j - 1] for j in range(orders.n_du)]
        cols += [y[k - 1 - i] for i in range(orders.na)]
        for e, (e_nb, e_nk) in enumerate(orders.extra):
            cols += [v[k - e_nk - j, e] for j in range(e_nb)]
        cols_all.append(np.column_stack(cols))
        targets.append(y[k])
    return np.vstack(cols_all), np.concatenate(targets)
