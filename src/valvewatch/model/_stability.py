"""Checks of a fitted network: the held-input stability probe and the output-feedback slopes."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._network import Orders, Scaling, extra_lags
from ._records import Records

__all__ = ["max_output_slopes", "probe_stable"]


def probe_stable(
    theta: NDArray[np.float64],
    orders: Orders,
    scaling: Scaling,
    rec: Records,
    n_sig: int,
    hold: int = 150,
) -> bool:
    """Free-run under held inputs across the training range: no oscillation, no runaway.

    A staircase of held levels (2nd..98th percentile of the training
    input, up, down and interleaved, ``hold`` samples each) is run in
    free-run. The model is *stable* when every output is finite and, at
    the end of every hold, (a) the output does not oscillate: over the
    last 50 samples either its peak-to-peak is below 0.2 % of the output
    span or its increments change sign at most twice (a slow monotone
    approach to rest is allowed; the paper's valve itself creeps to rest
    inside its friction band), and (b) at every level but the lowest and
    the highest it has not run into the output clip, which lies outside
    everything seen in training. At the two extreme levels the held input
    can demand a position beyond the training outputs (a valve rests near
    its demand, and a 3000-sample training record seldom holds the input at
    its 2nd percentile long enough to get there): a network that saturates
    at the clip there extrapolates, it does not run away, and a runaway
    shows at the inner levels too. Extra inputs are held at their training
    medians throughout.
    """
    from ._kernels import free_run_batch

    lo, hi = np.quantile(rec.u, [0.02, 0.98])
    levels = np.linspace(lo, hi, 8)
    seq = np.concatenate([levels, levels[::-1], levels[::2], levels[1::2][::-1]])
    u = np.repeat(seq, hold)[None, :]
    lag = orders.max_lag
    y0 = np.full((1, lag), float(np.clip(seq[0], scaling.y_low, scaling.y_high)))
    out = np.empty_like(u)
    v = np.broadcast_to(np.median(rec.v, axis=0), (1, u.shape[1], rec.v.shape[1]))
    e_nb, e_nk = extra_lags(orders)
    free_run_batch(
        theta, u, np.ascontiguousarray(v), y0, orders.na, orders.nb, orders.nk, orders.n_du,
        e_nb, e_nk, scaling.x_offset, scaling.x_scale, scaling.y_low, scaling.y_high, n_sig, out,
    )  # fmt: skip
    if not np.all(np.isfinite(out)):
        return False
    span = scaling.y_high - scaling.y_low
    tails = out[0].reshape(-1, hold)[:, -50:]
    ptp = tails.max(axis=1) - tails.min(axis=1)
    steps = np.diff(tails, axis=1)
    sig = np.where(np.abs(steps) > 1e-6 * span, np.sign(steps), 0.0)
    changes = np.array([np.count_nonzero(np.diff(r[r != 0])) for r in sig])
    oscillating = (ptp > 0.002 * span) & (changes > 2)
    margin = 1e-9 * span
    at_clip = (tails[:, -1] <= scaling.y_low + margin) | (tails[:, -1] >= scaling.y_high - margin)
    inner = (seq > levels[0]) & (seq < levels[-1])
    return bool(not np.any(oscillating) and not np.any(at_clip & inner))


def max_output_slopes(
    members: NDArray[np.float64],
    xs: NDArray[np.float64],
    orders: Orders,
    scaling: Scaling,
    n_sig: int,
) -> NDArray[np.float64]:
    """Slopes ``d f / d y[k-1-i]`` at each row of ``xs`` (of the member largest in magnitude)."""
    from ._kernels import output_slopes

    best = np.zeros((xs.shape[0], orders.na))
    out = np.empty((xs.shape[0], orders.na))
    for th in members:
        output_slopes(
            th,
            np.ascontiguousarray(xs),
            scaling.x_scale,
            orders.nb + orders.n_du,
            orders.na,
            n_sig,
            out,
        )
        pick = np.sum(np.abs(out), axis=1) > np.sum(np.abs(best), axis=1)
        best[pick] = out[pick]
    return best
