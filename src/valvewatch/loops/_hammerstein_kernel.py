"""The compiled grid search of the Hammerstein stiction fit (see ``_hammerstein``)."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from ..valve import ChoudhuryState, choudhury_step

__all__: list[str] = []


@numba.njit(cache=True, nogil=True)
def _position(op: NDArray[np.float64], s: float, j: float, y0: float) -> NDArray[np.float64]:
    """Choudhury's valve at rest at ``y0`` (inside its band) before the first sample."""
    h = 0.5 * (s + j)
    st = ChoudhuryState(op[0], y0, 0.0, 1.0, y0 - h, y0 + h)
    out = np.empty(op.size)
    for k in range(op.size):
        st, out[k] = choudhury_step(st, op[k], s, j)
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
    the process's gain has the sign the controller's action says."""
    n = op.size
    ns = sizes.size
    best = np.full(ns, np.inf)
    arg = np.zeros((ns, 5))
    y = np.empty(n)
    sp = pv.sum()
    spp = (pv * pv).sum()
    for i in range(ns):
        s = sizes[i]
        for jf in jump_fractions:
            j = jf * s
            for off in offsets:
                if s == 0.0 and (jf != jump_fractions[0] or off != offsets[0]):
                    continue
                mv = _position(op, s, j, op[0] + off * 0.5 * (s + j))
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
