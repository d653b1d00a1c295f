"""The network's recurrence compiled with numba: free-run and one-step runs, sensitivities.

The network and the parameter layout are described in ``_network``. numba takes
longer to import and to load its compiled functions than a short record takes to
run, so this module is imported by the functions that run a network, not with
the package.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["forward", "free_run_batch", "free_run_rows", "free_run_serial", "output_slopes"]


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


@numba.njit(cache=True)
def _free_run_row(
    theta: NDArray[np.float64],
    ur: NDArray[np.float64],
    vr: NDArray[np.float64],
    y0: NDArray[np.float64],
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
    hist: NDArray[np.float64],
) -> None:
    """Free-run prediction of one record ``ur`` (extra inputs ``vr``, (n, n_extra)) from
    the initial state ``y0`` into ``hist``."""
    n = ur.size
    d = nb + n_du + na + int(e_nb.sum())
    lag = y0.size
    xs = np.empty(d)
    for k in range(min(lag, n)):
        hist[k] = y0[k]
    for k in range(lag, n):
        _regressors(ur, vr, hist, k, na, nb, nk, n_du, e_nb, e_nk, x_off, x_scale, xs)
        f = _net(theta, xs, d, n_sig)
        hist[k] = min(max(f, y_low), y_high)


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
    for r in numba.prange(u.shape[0]):
        _free_run_row(
            theta, u[r], v[r], y_init[r], na, nb, nk, n_du, e_nb, e_nk,
            x_off, x_scale, y_low, y_high, n_sig, out[r],
        )  # fmt: skip


@numba.njit(cache=True)
def free_run_serial(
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
    """:func:`free_run_batch` in this thread, row by row (the same numbers).

    For a batch of one (the streaming detector's few new samples) the parallel
    version's thread start costs far more than the prediction.
    """
    for r in range(u.shape[0]):
        _free_run_row(
            theta, u[r], v[r], y_init[r], na, nb, nk, n_du, e_nb, e_nk,
            x_off, x_scale, y_low, y_high, n_sig, out[r],
        )  # fmt: skip


@numba.njit(cache=True)
def free_run_rows(
    theta: NDArray[np.float64],
    u: NDArray[np.float64],
    n: NDArray[np.int64],
    y_init: NDArray[np.float64],
    na: int,
    nb: int,
    nk: int,
    n_du: int,
    x_off: NDArray[np.float64],
    x_scale: NDArray[np.float64],
    y_low: NDArray[np.float64],
    y_high: NDArray[np.float64],
    n_sig: int,
    out: NDArray[np.float64],
) -> None:
    """Free runs of many networks of one shape (orders and sigmoids), in this thread.

    Row ``r`` runs the parameters ``theta[r]`` with the scaling ``x_off[r]``,
    ``x_scale[r]``, ``y_low[r]``, ``y_high[r]`` over its first ``n[r]`` inputs ``u[r]``
    from ``y_init[r]`` (lag,) into ``out[r, :n[r]]``: per row the numbers of
    :func:`free_run_serial` (single-input networks; the rest of a row is not touched).
    """
    no_lags = np.zeros(0, dtype=np.int64)
    v = np.empty((u.shape[1], 0))
    for r in range(u.shape[0]):
        k = n[r]
        _free_run_row(
            theta[r], u[r, :k], v[:k], y_init[r], na, nb, nk, n_du, no_lags, no_lags,
            x_off[r], x_scale[r], y_low[r], y_high[r], n_sig, out[r, :k],
        )  # fmt: skip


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
