"""The normal equations of a Levenberg-Marquardt step, compiled with numba.

Imported by the step that needs them, not with the package: numba takes longer to
load than a command that trains nothing takes to run.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["normal_equations"]


@numba.njit(cache=True, fastmath=True)
def normal_equations(
    jac_t: NDArray[np.float64],
    r: NDArray[np.float64],
    h: NDArray[np.float64],
    g: NDArray[np.float64],
) -> None:
    """``h = J'J`` and ``g = J'r`` from ``jac_t = J'`` (n, m), single-threaded.

    Written as contiguous dot products so that they vectorise; single-threaded so
    that BLAS threads do not fight over the cores of a busy machine.
    """
    n, m = jac_t.shape
    for i in range(n):
        a = jac_t[i]
        s = 0.0
        for k in range(m):
            s += a[k] * r[k]
        g[i] = s
        for j in range(i, n):
            b = jac_t[j]
            s = 0.0
            for k in range(m):
                s += a[k] * b[k]
            h[i, j] = s
            h[j, i] = s
