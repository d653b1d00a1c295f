"""``sinusoid``: ``sin(omega * a . xs + phi)`` along random unit directions ``a``."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .base import BasisFamily, unit_directions

__all__ = ["Sinusoid"]


class Sinusoid(BasisFamily):
    """Ridge sinusoids; frequencies ``omega`` uniform in 0.5..3, phases uniform in 0..2 pi."""

    name = "sinusoid"

    def fit(self, xs: NDArray[np.float64], rng: np.random.Generator) -> Sinusoid:
        k = self.n_units
        self.directions_ = unit_directions(rng, k, xs.shape[1])
        self.omega_ = rng.uniform(0.5, 3.0, size=k)
        self.phase_ = rng.uniform(0.0, 2 * np.pi, size=k)
        return self

    def transform(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        out: NDArray[np.float64] = np.sin((xs @ self.directions_.T) * self.omega_ + self.phase_)
        return out
