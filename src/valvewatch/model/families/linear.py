"""``linear``: the regressors themselves, ``xs_i``."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .base import BasisFamily

__all__ = ["Linear"]


class Linear(BasisFamily):
    """One unit per regressor: ``phi_i(xs) = xs_i``; no internal parameters."""

    name = "linear"

    def fit(self, xs: NDArray[np.float64], rng: np.random.Generator) -> Linear:
        return self

    def transform(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array(xs, dtype=np.float64, copy=True)
