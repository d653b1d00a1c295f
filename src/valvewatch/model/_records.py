"""Records as the kernels see them: signals stored end to end with segment bounds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ._network import Orders

__all__ = ["Records", "as_records", "regressor_matrix"]


@dataclass(frozen=True, eq=False)
class Records:
    """One or more input/output records, concatenated.

    ``u[starts[s]:stops[s]]`` is segment ``s``; a recurrence never crosses a
    segment bound.
    """

    u: NDArray[np.float64]
    y: NDArray[np.float64]
    starts: NDArray[np.int64]
    stops: NDArray[np.int64]

    @property
    def n_samples(self) -> int:
        return int(self.u.size)

    def scored(self, lag: int) -> NDArray[np.bool_]:
        """Mask of the samples the model predicts (all but each segment's first ``lag``)."""
        m = np.zeros(self.u.size, dtype=bool)
        for a, b in zip(self.starts, self.stops, strict=True):
            m[a + lag : b] = True
        return m


def _pieces(x: ArrayLike | Sequence[ArrayLike], name: str) -> list[NDArray[np.float64]]:
    if isinstance(x, list | tuple):
        arrs = [np.asarray(p, dtype=np.float64) for p in x]
        if not arrs or any(a.ndim != 1 for a in arrs):
            raise ParameterError(
                f"The '{name}' argument must be an array of shape (n,) or (batch, n), or a "
                "non-empty list of 1-D arrays (one per segment)."
            )
        return arrs
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        return [a]
    if a.ndim == 2:
        return list(a)
    raise ParameterError(
        f"The '{name}' argument must have shape (n,) or (batch, n). Got shape {a.shape}."
    )


def as_records(
    u: ArrayLike | Sequence[ArrayLike],
    y: ArrayLike | Sequence[ArrayLike],
    orders: Orders,
    *,
    names: tuple[str, str] = ("u", "y"),
) -> Records:
    """Check and concatenate input/output records for the kernels."""
    up = _pieces(u, names[0])
    yp = _pieces(y, names[1])
    if len(up) != len(yp) or any(a.shape != b.shape for a, b in zip(up, yp, strict=False)):
        raise ParameterError(
            f"The '{names[0]}' and '{names[1]}' arguments must have the same shapes. "
            f"Got {[a.shape for a in up]} and {[b.shape for b in yp]}."
        )
    lag = orders.max_lag
    for a, b in zip(up, yp, strict=True):
        if a.size <= lag + 1:
            raise ParameterError(
                f"Every record must have more than {lag + 1} samples for orders {orders}. "
                f"Got {a.size}."
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ParameterError(
                f"The '{names[0]}' and '{names[1]}' arguments must not contain NaN or inf."
            )
    sizes = np.array([a.size for a in up], dtype=np.int64)
    stops = np.cumsum(sizes)
    starts = stops - sizes
    return Records(
        u=np.ascontiguousarray(np.concatenate(up)),
        y=np.ascontiguousarray(np.concatenate(yp)),
        starts=starts.astype(np.int64),
        stops=stops.astype(np.int64),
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
        k = np.arange(lag, b - a)
        cols = [u[k - orders.nk - j] for j in range(orders.nb)]
        cols += [u[k - orders.nk - j] - u[k - orders.nk - j - 1] for j in range(orders.n_du)]
        cols += [y[k - 1 - i] for i in range(orders.na)]
        cols_all.append(np.column_stack(cols))
        targets.append(y[k])
    return np.vstack(cols_all), np.concatenate(targets)
