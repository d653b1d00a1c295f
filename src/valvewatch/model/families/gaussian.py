"""``gaussian``: fuzzy membership functions ``exp(-||xs - c||**2 / (2 s**2))``."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._radial import Radial

__all__ = ["Gaussian"]


class Gaussian(Radial):
    """Gaussian memberships centred on data points; 1 at the centre."""

    name = "gaussian"

    def profile(self, r2: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.exp(-0.5 * r2)
