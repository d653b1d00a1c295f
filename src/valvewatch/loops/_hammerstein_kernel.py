"""The compiled grid search of the Hammerstein stiction fit (see ``_hammerstein``)."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from ..valve import ChoudhuryState, choudhury_step

__all__: list[str] = []


@numba.njit(cache=True, nogil=True)
def op_corners(op: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The OP with the corner of each reversal put back between its samples, and where
    each sample of ``op`` is in it.

    A sampled OP misses its true extreme at a reversal (where a sticking valve sticks,
    and in a limit cycle where it slipped): the corner lies between two samples, beyond
    both. Where the OP turns at sample ``k``, the straight lines through the two samples
    on either side meet beyond ``op[k]`` within a sample of it (the line through ``k - 1``
    and ``k`` with the one through ``k + 1`` and ``k + 2``, or the one through ``k - 2``
    and ``k - 1`` with the one through ``k`` and ``k + 1``; the farther of the two when
    both meet there); that corner is put in the sequence on its side of ``k``. Everywhere
    else the OP is as sampled."""
    n = op.size
    fine = np.empty(2 * n)
    at = np.empty(n, np.int64)
    m = 0
    for k in range(n):
        h, side = op[k], 0
        if 2 <= k < n - 2:
            d0, d1 = op[k - 1] - op[k - 2], op[k] - op[k - 1]
            d2, d3 = op[k + 1] - op[k], op[k + 2] - op[k + 1]
            if d1 * d2 < 0.0:
                if d1 * d3 < 0.0:
                    u = (d2 - d3) / (d1 - d3)
                    if 0.0 < u < 1.0:
                        h, side = op[k] + d1 * u, 1
                if d0 * d1 > 0.0:
                    u = (d1 - d0) / (d0 - d2)
                    # of two corners, the farther: the other's lines are the one side
                    if -1.0 < u < 0.0 and abs(d2 * u) > abs(h - op[k]):
                        h, side = op[k] + d2 * u, -1
        if side < 0:
            fine[m] = h
            m += 1
        at[k] = m
        fine[m] = op[k]
        m += 1
        if side > 0:
            fine[m] = h
            m += 1
    return fine[:m], at


@numba.njit(cache=True, nogil=True)
def _position(
    fine: NDArray[np.float64], at: NDArray[np.int64], s: float, j: float, y0: float
) -> NDArray[np.float64]:
    """Choudhury's valve at rest at ``y0`` (inside its band) before the first sample,
    driven by the OP with its corners (:func:`op_corners`), at the OP's samples ``at``."""
    h = 0.5 * (s + j)
    st = ChoudhuryState(fine[0], y0, 0.0, 1.0, y0 - h, y0 + h)
    out = np.empty(at.size)
    q = 0
    for k in range(fine.size):
        st, y = choudhury_step(st, fine[k], s, j)
        if q < at.size and at[q] == k:
            out[q] = y
            q += 1
    return out


@numba.njit(cache=True, nogil=True)
def _lag(x: NDArray[np.float64], a: float, d: int, out: NDArray[np.float64]) -> None:
    """``out``: ``x`` delayed ``d`` samples through a first-order lag of pole ``a``
    (at rest at ``x[0]`` before the record)."""
    s = x[0]
    for k in range(x.size):
        xi = x[k - d] if k >= d else x[0]
        s = a * s + (1.0 - a) * xi
        out[k] = s


@numba.njit(cache=True, nogil=True)
def _sse_static(
    y: NDArray[np.float64], d: int, pv: NDArray[np.float64], sp: float, spp: float
) -> tuple[float, float]:
    """Residual of ``pv ~ g x + c`` with ``x[k] = y[k - d]`` (``y[0]`` before), and ``g``.

    ``sp`` and ``spp`` are the PV's sum and sum of squares."""
    n = pv.size
    sx = sxx = sxp = 0.0
    for k in range(n):
        x = y[k - d] if k >= d else y[0]
        sx += x
        sxx += x * x
        sxp += x * pv[k]
    vxx = sxx - sx * sx / n
    vpp = spp - sp * sp / n
    if vxx <= 1e-12 * (sxx + 1e-300):
        return max(vpp, 0.0), 0.0
    vxp = sxp - sx * sp / n
    return max(vpp - vxp * vxp / vxx, 0.0), vxp / vxx


@numba.njit(cache=True, nogil=True)
def _lags(
    x: NDArray[np.float64],
    poles: NDArray[np.float64],
    out: NDArray[np.float64],
    sums: NDArray[np.float64],
    squares: NDArray[np.float64],
) -> None:
    """``out[p]``: :func:`_lag` of ``x`` without dead time for each pole, in one pass (the
    poles' recursions side by side), with the sum and sum of squares of each row."""
    npoles = poles.size
    s = np.full(npoles, x[0])
    sums[:] = 0.0
    squares[:] = 0.0
    for k in range(x.size):
        xk = x[k]
        for p in range(npoles):
            v = poles[p] * s[p] + (1.0 - poles[p]) * xk
            s[p] = v
            out[p, k] = v
            sums[p] += v
            squares[p] += v * v


#: Dead times whose products with the PV :func:`_cross` sums in one pass (0 to this).
CROSS_LAGS = 10


@numba.njit(cache=True, nogil=True, fastmath={"contract", "reassoc"})
def _cross(y: NDArray[np.float64], pv: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """``out[d] = y[: n - d] @ pv[d:]`` for ``d = 0 .. CROSS_LAGS``, in one pass over ``y``
    (eleven sums side by side, which the processor runs in parallel)."""
    n = y.size
    m = max(n - CROSS_LAGS, 0)
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = a9 = a10 = 0.0
    for k in range(m):
        v = y[k]
        a0 += v * pv[k]
        a1 += v * pv[k + 1]
        a2 += v * pv[k + 2]
        a3 += v * pv[k + 3]
        a4 += v * pv[k + 4]
        a5 += v * pv[k + 5]
        a6 += v * pv[k + 6]
        a7 += v * pv[k + 7]
        a8 += v * pv[k + 8]
        a9 += v * pv[k + 9]
        a10 += v * pv[k + 10]
    out[0], out[1], out[2], out[3], out[4], out[5] = a0, a1, a2, a3, a4, a5
    out[6], out[7], out[8], out[9], out[10] = a6, a7, a8, a9, a10
    for d in range(CROSS_LAGS + 1):
        acc = out[d]
        for k in range(m, n - d):
            acc += y[k] * pv[k + d]
        out[d] = acc


@numba.njit(cache=True, nogil=True)
def _sse_delays(
    y: NDArray[np.float64],
    sy: float,
    syy: float,
    delays: NDArray[np.int64],
    pv: NDArray[np.float64],
    head: NDArray[np.float64],
    cross: NDArray[np.float64],
    sp: float,
    spp: float,
    sse: NDArray[np.float64],
    gain: NDArray[np.float64],
) -> None:
    """:func:`_sse_static` for every dead time at once: ``x[k] = y[k - d]`` (``y[0]``
    before) has the sums of ``y`` without its last ``d`` samples plus ``d`` times ``y[0]``,
    and its product with the PV is ``cross[d]`` (:func:`_cross`) plus ``y[0]`` times the
    PV's first ``d`` samples summed (``head[d]``)."""
    n = pv.size
    y0 = y[0]
    vpp = spp - sp * sp / n
    for i in range(delays.size):
        d = delays[i]
        m = n - d
        sx, sxx = sy, syy
        for k in range(m, n):
            sx -= y[k]
            sxx -= y[k] * y[k]
        sx += d * y0
        sxx += d * y0 * y0
        if d <= CROSS_LAGS:
            sxp = y0 * head[d] + cross[d]
        else:
            sxp = y0 * head[d]
            for k in range(m):
                sxp += y[k] * pv[k + d]
        vxx = sxx - sx * sx / n
        if vxx <= 1e-12 * (sxx + 1e-300):
            sse[i], gain[i] = max(vpp, 0.0), 0.0
        else:
            vxp = sxp - sx * sp / n
            sse[i], gain[i] = max(vpp - vxp * vxp / vxx, 0.0), vxp / vxx


@numba.njit(cache=True, nogil=True)
def hammerstein_grid(
    op: NDArray[np.float64],
    pv: NDArray[np.float64],
    sizes: NDArray[np.float64],
    jump_fractions: NDArray[np.float64],
    offsets: NDArray[np.float64],
    poles: NDArray[np.float64],
    delays: NDArray[np.int64],
    sign: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """For every size: the least residual of ``pv ~ g x + c`` over the grid, and its
    (J, offset, pole, delay, gain); ``x`` is the valve's position through the lag and
    the dead time. A gain of the sign opposite to ``sign`` (when not 0) is not allowed:
    the process's gain has the sign the controller's action says.

    The same search as :func:`hammerstein_grid_reference`, with the dead times' sums
    shared: one pass of the lags of every pole and one pass for the products of every dead
    time with the PV."""
    n = op.size
    ns = sizes.size
    best = np.full(ns, np.inf)
    arg = np.zeros((ns, 5))
    ys = np.empty((poles.size, n))
    sy, syy = np.empty(poles.size), np.empty(poles.size)
    sp = pv.sum()
    spp = (pv * pv).sum()
    head = np.zeros(delays.max() + 2)
    for k in range(1, head.size):
        head[k] = head[k - 1] + pv[k - 1]
    cross = np.empty(CROSS_LAGS + 1)
    sse = np.empty(delays.size)
    gain = np.empty(delays.size)
    flat = spp - sp * sp / n
    fine, at = op_corners(op)
    for i in range(ns):
        s = sizes[i]
        for jf in jump_fractions:
            j = jf * s
            for off in offsets:
                if s == 0.0 and (jf != jump_fractions[0] or off != offsets[0]):
                    continue
                mv = _position(fine, at, s, j, op[0] + off * 0.5 * (s + j))
                _lags(mv, poles, ys, sy, syy)
                for p in range(poles.size):
                    y = ys[p]
                    _cross(y, pv, cross)
                    _sse_delays(y, sy[p], syy[p], delays, pv, head, cross, sp, spp, sse, gain)
                    for q in range(delays.size):
                        e, g = sse[q], gain[q]
                        if g * sign < 0.0:  # against the loop's action: no such process
                            e, g = flat, 0.0
                        if e < best[i]:
                            best[i] = e
                            arg[i, 0], arg[i, 1], arg[i, 2] = j, off, poles[p]
                            arg[i, 3], arg[i, 4] = delays[q], g
    return best, arg


@numba.njit(cache=True, nogil=True)
def hammerstein_grid_reference(
    op: NDArray[np.float64],
    pv: NDArray[np.float64],
    sizes: NDArray[np.float64],
    jump_fractions: NDArray[np.float64],
    offsets: NDArray[np.float64],
    poles: NDArray[np.float64],
    delays: NDArray[np.int64],
    sign: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`hammerstein_grid` written out sample by sample for every dead time (the
    slower form the tests hold the fast one to)."""
    n = op.size
    ns = sizes.size
    best = np.full(ns, np.inf)
    arg = np.zeros((ns, 5))
    y = np.empty(n)
    sp = pv.sum()
    spp = (pv * pv).sum()
    fine, at = op_corners(op)
    for i in range(ns):
        s = sizes[i]
        for jf in jump_fractions:
            j = jf * s
            for off in offsets:
                if s == 0.0 and (jf != jump_fractions[0] or off != offsets[0]):
                    continue
                mv = _position(fine, at, s, j, op[0] + off * 0.5 * (s + j))
                for a in poles:
                    _lag(mv, a, 0, y)
                    for d in delays:
                        e, g = _sse_static(y, d, pv, sp, spp)
                        if g * sign < 0.0:  # against the loop's action: no such process
                            e, g = spp - sp * sp / n, 0.0
                        if e < best[i]:
                            best[i] = e
                            arg[i, 0], arg[i, 1], arg[i, 2] = j, off, a
                            arg[i, 3], arg[i, 4] = d, g
    return best, arg
