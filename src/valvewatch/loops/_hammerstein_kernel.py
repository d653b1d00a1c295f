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
def _sse_integrating(
    y: NDArray[np.float64], d: int, pv: NDArray[np.float64], fixed: NDArray[np.float64]
) -> tuple[float, float]:
    """Residual of ``pv ~ g cumsum(x - mean x) + a k/n + c`` with ``x[k] = y[k - d]``, and ``g``.

    ``fixed`` holds the sums that do not depend on ``x``: ``sum (k/n)^2, sum k/n, n,
    sum (k/n) pv, sum pv, sum pv^2``."""
    n = pv.size
    mean = 0.0
    for k in range(n):
        mean += y[k - d] if k >= d else y[0]
    mean /= n
    c = scc = sck = sc = scp = 0.0
    for k in range(n):
        c += (y[k - d] if k >= d else y[0]) - mean
        t = k / n
        scc += c * c
        sck += c * t
        sc += c
        scp += c * pv[k]
    skk, sk, sn, skp, sp, spp = fixed[0], fixed[1], fixed[2], fixed[3], fixed[4], fixed[5]
    # normal equations [[scc, sck, sc], [sck, skk, sk], [sc, sk, sn]] w = [scp, skp, sp]
    m00, m01, m02, m11, m12, m22 = scc, sck, sc, skk, sk, sn
    c00 = m11 * m22 - m12 * m12
    c01 = m02 * m12 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    det = m00 * c00 + m01 * c01 + m02 * c02
    if abs(det) <= 1e-10 * abs(m00 * c00) or scc <= 0.0:
        vpp = spp - sp * sp / n
        return max(vpp, 0.0), 0.0
    c11 = m00 * m22 - m02 * m02
    c12 = m01 * m02 - m00 * m12
    c22 = m00 * m11 - m01 * m01
    w0 = (c00 * scp + c01 * skp + c02 * sp) / det
    w1 = (c01 * scp + c11 * skp + c12 * sp) / det
    w2 = (c02 * scp + c12 * skp + c22 * sp) / det
    return max(spp - (w0 * scp + w1 * skp + w2 * sp), 0.0), w0


@numba.njit(cache=True, nogil=True)
def hammerstein_grid(
    op: NDArray[np.float64],
    pv: NDArray[np.float64],
    sizes: NDArray[np.float64],
    jump_fractions: NDArray[np.float64],
    offsets: NDArray[np.float64],
    poles: NDArray[np.float64],
    delays: NDArray[np.int64],
    integ: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """For every size: the least residual and its (J, offset, pole, delay, gain)."""
    n = op.size
    ns = sizes.size
    best = np.full(ns, np.inf)
    arg = np.zeros((ns, 5))
    y = np.empty(n)
    sp = pv.sum()
    spp = (pv * pv).sum()
    t = np.arange(n) / n
    fixed = np.array([(t * t).sum(), t.sum(), float(n), (t * pv).sum(), sp, spp])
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
                        if integ:
                            e, g = _sse_integrating(y, d, pv, fixed)
                        else:
                            e, g = _sse_static(y, d, pv, sp, spp)
                        if e < best[i]:
                            best[i] = e
                            arg[i, 0], arg[i, 1], arg[i, 2] = j, off, a
                            arg[i, 3], arg[i, 4] = d, g
    return best, arg
