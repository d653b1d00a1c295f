"""The synthesis network: regressor orders, scaling, and the recurrence it runs.

The network maps the regressor vector ``x[k]`` (lagged inputs, lagged input
increments and lagged outputs, see :class:`Orders`) to the next output::

    xs     = (x - x_offset) / x_scale                      (standardised regressors)
    f(x)   = b + w . xs + sum_j v_j * tanh(a_j . xs + c_j)  (one linear neuron + N sigmoids)
    yhat_k = clip(f(x[k]), y_low, y_high)

The clip to the output range seen in training (widened by a margin) is part of
the model: it keeps every free-run trajectory bounded, as the valve's own
travel stops do.

Parameter vector layout (``n_params = 1 + d + N * (2 + d)``)::

    theta = [b, w_0 .. w_{d-1},  v_0, c_0, a_00 .. a_0{d-1},  v_1, c_1, a_10 ..]

The kernels work on records stored end to end in one array with segment
bounds ``starts``/``stops``: each segment is a separate recurrence (a gap in
the data restarts it). In each segment the first ``max_lag`` samples are the
initial state and are copied from ``y``; from there on the free-run
recurrence feeds back its own predictions, and the one-step mode uses the
measured outputs.

The forward sensitivities ``S[k, p] = d yhat_k / d theta_p`` are propagated
through the recurrence (real-time recurrent learning)::

    S[k] = df/dtheta + sum_i df/dy_{k-1-i} * S[k-1-i]   (zero where the clip is active)

The recurrence is compiled with numba in ``_kernels`` (imported when a network first
runs, as numba takes long to load); ``_free_run`` runs short records without it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import check_param

__all__ = ["Orders", "Scaling", "free_run_python", "n_params"]


@dataclass(frozen=True)
class Orders:
    """Regressor orders of the NARX predictor.

    Parameters
    ----------
    na : int
        Number of lagged outputs ``y[k-1] .. y[k-na]`` (at least 1: the model is recurrent).
    nb : int
        Number of lagged inputs ``u[k-nk] .. u[k-nk-nb+1]`` (at least 1).
    nk : int
        Input delay in samples (0 or more). With the simulator's timing
        (``u[k]`` held over ``[t_k, t_k+1)``) the natural delay is 1.
    n_du : int
        Number of lagged input increments ``u[k-nk-j] - u[k-nk-j-1]``,
        ``j = 0 .. n_du-1`` (0 or more).
    """

    na: int = 1
    nb: int = 1
    nk: int = 1
    n_du: int = 0

    def __post_init__(self) -> None:
        for name, low in (("na", 1), ("nb", 1), ("nk", 0), ("n_du", 0)):
            v = getattr(self, name)
            is_int = isinstance(v, int | np.integer) and not isinstance(v, bool)
            ok = bool(is_int and low <= v <= 50)
            check_param("Orders", name, ok, f"an integer {low}..50", v)

    @property
    def n_regressors(self) -> int:
        """Dimension ``d`` of the regressor vector."""
        return self.nb + self.n_du + self.na

    @property
    def max_lag(self) -> int:
        """Samples of history the recurrence needs before its first prediction."""
        lag = max(self.na, self.nk + self.nb - 1)
        if self.n_du:
            lag = max(lag, self.nk + self.n_du)
        return max(lag, 1)

    def names(self) -> list[str]:
        """Human-readable names of the regressors, in order."""
        out = [f"u[k-{self.nk + j}]" if self.nk + j else "u[k]" for j in range(self.nb)]
        out += [f"du[k-{self.nk + j}]" if self.nk + j else "du[k]" for j in range(self.n_du)]
        out += [f"y[k-{i + 1}]" for i in range(self.na)]
        return out


@dataclass(frozen=True, eq=False)
class Scaling:
    """Standardisation of the regressors and the output clip range.

    Attributes
    ----------
    x_offset, x_scale : ndarray of shape (d,)
        ``xs = (x - x_offset) / x_scale``.
    y_low, y_high : float
        Output clip range (normalised units).
    """

    x_offset: NDArray[np.float64]
    x_scale: NDArray[np.float64]
    y_low: float
    y_high: float


def n_params(d: int, n_sigmoids: int) -> int:
    """Length of the parameter vector for ``d`` regressors and ``n_sigmoids`` units."""
    return 1 + d + n_sigmoids * (2 + d)


def free_run_python(
    theta: NDArray[np.float64],
    u: NDArray[np.float64],
    y_init: NDArray[np.float64],
    na: int,
    nb: int,
    nk: int,
    n_du: int,
    x_off: NDArray[np.float64],
    x_scale: NDArray[np.float64],
    y_low: float,
    y_high: float,
    n_sig: int,
    out: NDArray[np.float64],
) -> None:
    """The free run of ``_kernels.free_run_batch`` in plain Python, bit for bit.

    The same arguments, the same operations in the same order (``tanh`` as
    ``1 - 2 / (exp(2 z) + 1)``, +-1 when ``exp`` overflows), so the same numbers; about
    0.15 us per sample and parameter, which beats loading numba's compiled kernel for
    short records.
    """
    nbatch, n = u.shape
    d = nb + n_du + na
    lag = y_init.shape[1]
    th = [float(v) for v in theta]
    off = [float(v) for v in x_off]
    sc = [float(v) for v in x_scale]
    bias, lin = th[0], th[1 : 1 + d]
    units = [
        (th[p], th[p + 1], th[p + 2 : p + 2 + d])
        for p in range(1 + d, 1 + d + n_sig * (2 + d), 2 + d)
    ]
    exp = math.exp
    lo, hi = float(y_low), float(y_high)
    xs = [0.0] * d
    for r in range(nbatch):
        ur = [float(v) for v in u[r]]
        hist = [0.0] * n
        for k in range(min(lag, n)):
            hist[k] = float(y_init[r, k])
        for k in range(lag, n):
            m = 0
            for j in range(nb):
                xs[m] = (ur[k - nk - j] - off[m]) / sc[m]
                m += 1
            for j in range(n_du):
                xs[m] = (ur[k - nk - j] - ur[k - nk - j - 1] - off[m]) / sc[m]
                m += 1
            for i in range(na):
                xs[m] = (hist[k - 1 - i] - off[m]) / sc[m]
                m += 1
            f = bias
            for w, x in zip(lin, xs, strict=True):
                f += w * x
            for v, c, a in units:
                z = c
                for w, x in zip(a, xs, strict=True):
                    z += w * x
                try:
                    e = exp(2.0 * z)
                except OverflowError:
                    e = math.inf
                f += v * (1.0 - 2.0 / (e + 1.0))
            hist[k] = min(max(f, lo), hi)
        out[r] = hist
