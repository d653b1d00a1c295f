"""``wavelet``: Mexican-hat wavelets ``(1 - r**2) exp(-r**2 / 2)``, ``r = ||xs - c|| / s``."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._radial import Radial

__all__ = ["Wavelet"]


class Wavelet(Radial):
    """Mexican-hat wavelets centred on data points: 1 at the centre, 0 at ``r = 1``."""

    name = "wavelet"

    def profile(self, r2: NDArray[np.float64]) -> NDArray[np.float64]:
        out: NDArray[np.float64] = (1.0 - r2) * np.exp(-0.5 * r2)
        return out
