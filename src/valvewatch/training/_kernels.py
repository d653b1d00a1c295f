"""The normal equations of a Levenberg-Marquardt step, compiled with numba.

Imported by the step that needs them, not with the package: numba takes longer to
load than a command that trains nothing takes to run.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["normal_equations"]


@numba.njit(cache=True, inline="always")
def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """``a . b`` summed in eight interleaved lanes, then pairwise, then the tail.

    The order of every addition is fixed by the code, not by the compiler (no fastmath), so
    the sum is the same on every CPU: with fastmath the compiler reassociated the sum to
    the width of the machine's vectors, and one seed trained another network on a machine
    with other vector units. The eight lanes are independent, so they still vectorise.
    """
    m = a.shape[0]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    k = 0
    while k + 8 <= m:
        s0 += a[k] * b[k]
        s1 += a[k + 1] * b[k + 1]
        s2 += a[k + 2] * b[k + 2]
        s3 += a[k + 3] * b[k + 3]
        s4 += a[k + 4] * b[k + 4]
        s5 += a[k + 5] * b[k + 5]
        s6 += a[k + 6] * b[k + 6]
        s7 += a[k + 7] * b[k + 7]
        k += 8
    tail = 0.0
    while k < m:
        tail += a[k] * b[k]
        k += 1
    return (((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))) + tail


@numba.njit(cache=True)
def normal_equations(
    jac_t: NDArray[np.float64],
    r: NDArray[np.float64],
    h: NDArray[np.float64],
    g: NDArray[np.float64],
) -> None:
    """``h = J'J`` and ``g = J'r`` from ``jac_t = J'`` (n, m), single-threaded.

    Written as contiguous dot products in a fixed order of summation (``_dot``), so that
    they vectorise and give the same sums on every machine; single-threaded so that BLAS
    threads do not fight over the cores of a busy machine.
    """
    n = jac_t.shape[0]
    for i in range(n):
        a = jac_t[i]
        g[i] = _dot(a, r)
        for j in range(i, n):
            s = _dot(a, jac_t[j])
            h[i, j] = s
            h[j, i] = s
