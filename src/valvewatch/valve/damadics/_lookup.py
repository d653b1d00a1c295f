"""Scalar helpers of the DAMADICS kernel: Simulink's saturation and 1-D look-up table.

numba's cache of the functions in other modules that call these does not notice edits
here: after changing this file, delete the package's ``__pycache__`` (see ``_model``).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["clip", "interp"]


@numba.njit(cache=True, inline="always")
def clip(x: float, lo: float, hi: float) -> float:
    """Simulink's Saturation block: ``x`` limited to ``lo..hi``."""
    return lo if x < lo else (hi if x > hi else x)


@numba.njit(cache=True)
def interp(x: float, xs: NDArray[np.float64], ys: NDArray[np.float64]) -> float:
    """Simulink's 1-D look-up: linear interpolation, linear extrapolation at the ends."""
    n = xs.size
    i = 0
    if x >= xs[n - 1]:
        i = n - 2
    elif x > xs[0]:
        while x > xs[i + 1]:
            i += 1
    return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])
