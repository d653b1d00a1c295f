"""The synthesis step: one linear neuron plus ``N`` sigmoid units, and their starting points.

The linear neuron starts at the least-squares ARX fit. Sigmoid units are
started so that their transitions lie inside the data (in the spirit of
Nguyen-Widrow): a fraction ``along`` of them point along the ARX *increment
direction* - the combination of regressors along which the ARX model moves
its output, ``d(yhat[k] - y[k-1])/d xs`` - slightly perturbed, with their
offsets at random quantiles of the data's projection; the rest point in
random directions. For a valve, whose motion depends on the error between
demand and position, the increment direction is that error, so the units
start where the deadband and the velocity limit are.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._network import Orders

__all__ = ["arx_init", "grow", "increment_direction", "random_units"]


def arx_init(xs: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Bias and linear weights of the least-squares one-step ARX fit on standardised ``xs``."""
    a = np.column_stack([np.ones(len(t)), xs])
    coef, *_ = np.linalg.lstsq(a, t, rcond=None)
    return np.asarray(coef, dtype=np.float64)


def increment_direction(
    lin: NDArray[np.float64], orders: Orders, x_scale: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Unit vector (standardised regressor space) along which the ARX increment changes."""
    dirv = np.array(lin[1:], dtype=np.float64)
    first_y = orders.nb + orders.n_du
    dirv[first_y] -= x_scale[first_y]  # subtract the persistence y[k-1]
    nrm = float(np.linalg.norm(dirv))
    if not np.isfinite(nrm) or nrm < 1e-12:
        dirv = np.zeros_like(dirv)
        dirv[0] = 1.0
        return dirv
    return dirv / nrm


def random_units(
    xs: NDArray[np.float64],
    dirv: NDArray[np.float64],
    n: int,
    rng: np.random.Generator,
    *,
    along: float = 1.0,
    out_scale: float = 0.01,
) -> NDArray[np.float64]:
    """Parameters ``[v, c, a_0 .. a_{d-1}]`` of ``n`` new sigmoid units, shape (n, 2 + d)."""
    d = xs.shape[1]
    out = np.empty((n, 2 + d))
    sub = xs[:: max(1, xs.shape[0] // 1000)]
    for j in range(n):
        a = np.asarray(
            dirv + 0.05 * rng.normal(size=d) if rng.random() < along else rng.normal(size=d),
            dtype=np.float64,
        )
        a = a / float(np.linalg.norm(a))
        z = sub @ a
        spread = float(z.std()) or 1.0
        centre = float(np.quantile(z, rng.uniform(0.05, 0.95)))
        slope = rng.uniform(2.0, 10.0) / spread
        out[j, 0] = out_scale * rng.normal()
        out[j, 1] = -slope * centre
        out[j, 2:] = slope * a
    return out


def grow(theta: NDArray[np.float64], d: int, new_units: NDArray[np.float64]) -> NDArray[np.float64]:
    """Append units to a parameter vector."""
    if new_units.size == 0:
        return theta.copy()
    return np.concatenate([theta, new_units.ravel()])
