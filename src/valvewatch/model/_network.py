"""The synthesis network: regressor orders, scaling, and the recurrence it runs.

The network maps the regressor vector ``x[k]`` (lagged inputs, lagged input
increments, lagged outputs and the lags of any extra measured inputs, in that
order, see :class:`Orders`) to the next output::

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
measured outputs. Extra measured inputs (``v``, shape (n, n_extra)) enter the
regressors after the lagged outputs, so a network without them is laid out,
and computes, exactly as before they existed.

The forward sensitivities ``S[k, p] = d yhat_k / d theta_p`` are propagated
through the recurrence (real-time recurrent learning)::

    S[k] = df/dtheta + sum_i df/dy_{k-1-i} * S[k-1-i]   (zero where the clip is active)

The recurrence is compiled with numba in ``_kernels`` (imported when a network first
runs, as numba takes long to load); :func:`free_run_python` runs short records without it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import check_param

__all__ = [
    "MAX_EXTRA_INPUTS",
    "Orders",
    "Scaling",
    "extra_lags",
    "free_run_python",
    "n_params",
    "no_extra",
]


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
    extra : tuple of (int, int)
        One ``(nb, nk)`` pair per extra measured input ``v_i`` (a multi-input
        predictor): its lags ``v_i[k-nk] .. v_i[k-nk-nb+1]`` follow the lagged
        outputs among the regressors. Empty (the default): the single-input model.
    """

    na: int = 1
    nb: int = 1
    nk: int = 1
    n_du: int = 0
    extra: tuple[tuple[int, int], ...] = ()

    def __post_init__(self) -> None:
        for name, low in (("na", 1), ("nb", 1), ("nk", 0), ("n_du", 0)):
            v = getattr(self, name)
            check_param("Orders", name, _order_ok(v, low), f"an integer {low}..50", v)
        ok = isinstance(self.extra, tuple) and len(self.extra) <= MAX_EXTRA_INPUTS
        ok = ok and all(
            isinstance(e, tuple) and len(e) == 2 and _order_ok(e[0], 1) and _order_ok(e[1], 0)
            for e in self.extra
        )
        check_param(
            "Orders",
            "extra",
            ok,
            f"a tuple of at most {MAX_EXTRA_INPUTS} (nb 1..50, nk 0..50) pairs",
            self.extra,
        )
        object.__setattr__(self, "extra", tuple((int(b), int(k)) for b, k in self.extra))

    @property
    def n_extra(self) -> int:
        """Number of extra measured inputs."""
        return len(self.extra)

    @property
    def n_regressors(self) -> int:
        """Dimension ``d`` of the regressor vector."""
        return self.nb + self.n_du + self.na + sum(b for b, _ in self.extra)

    @property
    def max_lag(self) -> int:
        """Samples of history the recurrence needs before its first prediction."""
        lag = max(self.na, self.nk + self.nb - 1)
        if self.n_du:
            lag = max(lag, self.nk + self.n_du)
        for b, k in self.extra:
            lag = max(lag, k + b - 1)
        return max(lag, 1)

    def names(self) -> list[str]:
        """Human-readable names of the regressors, in order (extra inputs ``u2``, ``u3`` ...)."""

        def lags(sig: str, nk: int, n: int) -> list[str]:
            return [f"{sig}[k-{nk + j}]" if nk + j else f"{sig}[k]" for j in range(n)]

        out = lags("u", self.nk, self.nb) + lags("du", self.nk, self.n_du)
        out += [f"y[k-{i + 1}]" for i in range(self.na)]
        for i, (b, k) in enumerate(self.extra):
            out += lags(f"u{i + 2}", k, b)
        return out


#: Most extra measured inputs a predictor takes.
MAX_EXTRA_INPUTS = 16


def _order_ok(v: object, low: int) -> bool:
    is_int = isinstance(v, int | np.integer) and not isinstance(v, bool)
    return bool(is_int and low <= v <= 50)  # type: ignore[operator]


def extra_lags(orders: Orders) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The extra inputs' ``nb`` and ``nk`` as int64 arrays, for the kernels."""
    nb = np.array([b for b, _ in orders.extra], dtype=np.int64)
    nk = np.array([k for _, k in orders.extra], dtype=np.int64)
    return nb, nk


def no_extra(n: int, batch: int | None = None) -> NDArray[np.float64]:
    """The extra-input array of a single-input record: shape (n, 0) or (batch, n, 0)."""
    return np.empty((n, 0) if batch is None else (batch, n, 0))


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
    v: NDArray[np.float64],
    y_init: NDArray[np.float64],
    na: int,
    nb: int,
    nk: int,
    n_du: int,
    e_nb: NDArray[np.int64],
    e_nk: NDArray[np.int64],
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
    short records. ``v`` (batch, n, n_extra) holds the extra inputs, with lags ``e_nb``
    and delays ``e_nk``.
    """
    nbatch, n = u.shape
    extra = [(int(b), int(k)) for b, k in zip(e_nb, e_nk, strict=True)]
    d = nb + n_du + na + sum(b for b, _ in extra)
    lag = y_init.shape[1]
    th = [float(x) for x in theta]
    off = [float(x) for x in x_off]
    sc = [float(x) for x in x_scale]
    bias, lin = th[0], th[1 : 1 + d]
    units = [
        (th[p], th[p + 1], th[p + 2 : p + 2 + d])
        for p in range(1 + d, 1 + d + n_sig * (2 + d), 2 + d)
    ]
    exp = math.exp
    lo, hi = float(y_low), float(y_high)
    xs = [0.0] * d
    for r in range(nbatch):
        ur = [float(x) for x in u[r]]
        vr = [[float(x) for x in col] for col in v[r].T]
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
            for ve, (be, ke) in zip(vr, extra, strict=True):
                for j in range(be):
                    xs[m] = (ve[k - ke - j] - off[m]) / sc[m]
                    m += 1
            f = bias
            for w, x in zip(lin, xs, strict=True):
                f += w * x
            for gain, c, a in units:
                z = c
                for w, x in zip(a, xs, strict=True):
                    z += w * x
                try:
                    e = exp(2.0 * z)
                except OverflowError:
                    e = math.inf
                f += gain * (1.0 - 2.0 / (e + 1.0))
            hist[k] = min(max(f, lo), hi)
        out[r] = hist
