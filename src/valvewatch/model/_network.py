"""The synthesis network: regressor orders, scaling, and its recurrence compiled with numba.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import check_param

__all__ = [
    "Orders",
    "Scaling",
    "extra_lags",
    "forward",
    "free_run_batch",
    "n_params",
    "no_extra",
    "output_slopes",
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


@numba.njit(cache=True, inline="always")
def _tanh(z: float) -> float:
    """``tanh`` as ``1 - 2 / (exp(2 z) + 1)``: about three times faster than libm's
    ``tanh`` here, exact to a few units in the last place, and +-1 (never NaN) when
    ``exp`` overflows."""
    return 1.0 - 2.0 / (math.exp(2.0 * z) + 1.0)


@numba.njit(cache=True, inline="always")
def _regressors(
    u: NDArray[np.float64],
    v: NDArray[np.float64],
    hist: NDArray[np.float64],
    k: int,
    na: int,
    nb: int,
    nk: int,
    n_du: int,
    e_nb: NDArray[np.int64],
    e_nk: NDArray[np.int64],
    x_off: NDArray[np.float64],
    x_scale: NDArray[np.float64],
    xs: NDArray[np.float64],
) -> None:
    """Standardised regressors at sample ``k``; ``hist`` holds the outputs used as lags,
    ``v`` (n, n_extra) the extra inputs with lags ``e_nb``, delays ``e_nk``."""
    m = 0
    for j in range(nb):
        xs[m] = (u[k - nk - j] - x_off[m]) / x_scale[m]
        m += 1
    for j in range(n_du):
        xs[m] = (u[k - nk - j] - u[k - nk - j - 1] - x_off[m]) / x_scale[m]
        m += 1
    for i in range(na):
        xs[m] = (hist[k - 1 - i] - x_off[m]) / x_scale[m]
        m += 1
    for e in range(e_nb.size):
        for j in range(e_nb[e]):
            xs[m] = (v[k - e_nk[e] - j, e] - x_off[m]) / x_scale[m]
            m += 1


@numba.njit(cache=True, inline="always")
def _net(theta: NDArray[np.float64], xs: NDArray[np.float64], d: int, n_sig: int) -> float:
    f = theta[0]
    for m in range(d):
        f += theta[1 + m] * xs[m]
    p = 1 + d
    for _j in range(n_sig):
        z = theta[p + 1]
        for m in range(d):
            z += theta[p + 2 + m] * xs[m]
        f += theta[p] * _tanh(z)
        p += 2 + d
    return f


@numba.njit(cache=True, inline="always")
def _max_lag(
    na: int, nb: int, nk: int, n_du: int, e_nb: NDArray[np.int64], e_nk: NDArray[np.int64]
) -> int:
    """:attr:`Orders.max_lag` for the kernels."""
    lag = max(na, nk + nb - 1)
    if n_du > 0:
        lag = max(lag, nk + n_du)
    for e in range(e_nb.size):
        lag = max(lag, e_nk[e] + e_nb[e] - 1)
    return max(lag, 1)


@numba.njit(cache=True, inline="always")
def _initial_state(
    y: NDArray[np.float64],
    yhat: NDArray[np.float64],
    sens: NDArray[np.float64],
    a: int,
    b: int,
    with_jac: bool,
) -> None:
    """Samples ``a:b`` start a segment: copies of ``y``, with zero sensitivities."""
    for k in range(a, b):
        yhat[k] = y[k]
        if with_jac:
            for p in range(sens.shape[1]):
                sens[k, p] = 0.0


@numba.njit(cache=True)
def forward(
    theta: NDArray[np.float64],
    u: NDArray[np.float64],
    ev: NDArray[np.float64],
    y: NDArray[np.float64],
    starts: NDArray[np.int64],
    stops: NDArray[np.int64],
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
    free_run: bool,
    with_jac: bool,
    yhat: NDArray[np.float64],
    sens: NDArray[np.float64],
) -> None:
    """Run the predictor over every segment; optionally the sensitivities ``sens``.

    ``yhat`` (n,) and ``sens`` (n, n_params) are written in place. In free-run
    mode the lagged outputs are the model's own predictions and the
    sensitivities are propagated through the recurrence; in one-step mode the
    lagged outputs are the measured ``y``. ``ev`` (n, n_extra) holds the extra
    inputs (n_extra = ``e_nb.size``, 0 for a single-input model).
    """
    d = nb + n_du + na + int(e_nb.sum())
    npar = theta.size
    lag = _max_lag(na, nb, nk, n_du, e_nb, e_nk)
    xs = np.empty(d)
    dfdx = np.empty(d)
    hist = yhat if free_run else y
    for s in range(starts.size):
        a0 = starts[s]
        b0 = stops[s]
        _initial_state(y, yhat, sens, a0, min(a0 + lag, b0), with_jac)
        for k in range(a0 + lag, b0):
            _regressors(u, ev, hist, k, na, nb, nk, n_du, e_nb, e_nk, x_off, x_scale, xs)
            if not with_jac:
                f = _net(theta, xs, d, n_sig)
                yhat[k] = min(max(f, y_low), y_high)
                continue
            # value, d f / d theta (into sens[k]) and d f / d xs
            f = theta[0]
            sens[k, 0] = 1.0
            for m in range(d):
                f += theta[1 + m] * xs[m]
                sens[k, 1 + m] = xs[m]
                dfdx[m] = theta[1 + m]
            p = 1 + d
            for _j in range(n_sig):
                z = theta[p + 1]
                for m in range(d):
                    z += theta[p + 2 + m] * xs[m]
                t = _tanh(z)
                v = theta[p]
                f += v * t
                g = v * (1.0 - t * t)
                sens[k, p] = t
                sens[k, p + 1] = g
                for m in range(d):
                    sens[k, p + 2 + m] = g * xs[m]
                    dfdx[m] += g * theta[p + 2 + m]
                p += 2 + d
            if f <= y_low or f >= y_high:
                yhat[k] = y_low if f <= y_low else y_high
                for q in range(npar):
                    sens[k, q] = 0.0
                continue
            yhat[k] = f
            if free_run:
                base = nb + n_du
                for i in range(na):
                    c = dfdx[base + i] / x_scale[base + i]
                    if c != 0.0:
                        for q in range(npar):
                            sens[k, q] += c * sens[k - 1 - i, q]


@numba.njit(cache=True, parallel=True)
def free_run_batch(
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
    """Free-run prediction of a batch of records ``u`` (batch, n) from ``y_init`` (batch, lag);
    ``v`` (batch, n, n_extra) holds the extra inputs."""
    nbatch, n = u.shape
    d = nb + n_du + na + int(e_nb.sum())
    lag = y_init.shape[1]
    for r in numba.prange(nbatch):
        xs = np.empty(d)
        ur = u[r]
        vr = v[r]
        hist = out[r]
        for k in range(min(lag, n)):
            hist[k] = y_init[r, k]
        for k in range(lag, n):
            _regressors(ur, vr, hist, k, na, nb, nk, n_du, e_nb, e_nk, x_off, x_scale, xs)
            f = _net(theta, xs, d, n_sig)
            hist[k] = min(max(f, y_low), y_high)


@numba.njit(cache=True)
def output_slopes(
    theta: NDArray[np.float64],
    xs_rows: NDArray[np.float64],
    x_scale: NDArray[np.float64],
    first_y: int,
    na: int,
    n_sig: int,
    out: NDArray[np.float64],
) -> None:
    """``df/dy[k-1-i]`` (unstandardised) at each row of standardised regressors ``xs_rows``."""
    n, d = xs_rows.shape
    for r in range(n):
        for i in range(na):
            out[r, i] = theta[1 + first_y + i]
        p = 1 + d
        for _j in range(n_sig):
            z = theta[p + 1]
            for m in range(d):
                z += theta[p + 2 + m] * xs_rows[r, m]
            t = _tanh(z)
            g = theta[p] * (1.0 - t * t)
            for i in range(na):
                out[r, i] += g * theta[p + 2 + first_y + i]
            p += 2 + d
        for i in range(na):
            out[r, i] /= x_scale[first_y + i]
