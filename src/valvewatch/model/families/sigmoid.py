"""``sigmoid``: ``tanh(a . xs + b)`` with random directions, slopes and offsets."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .base import BasisFamily, unit_directions

__all__ = ["Sigmoid"]


class Sigmoid(BasisFamily):
    """Ridge sigmoids: unit directions scaled by slopes uniform in 1..5, offsets normal."""

    name = "sigmoid"

    def fit(self, xs: NDArray[np.float64], rng: np.random.Generator) -> Sigmoid:
        k = self.n_units
        self.weights_ = unit_directions(rng, k, xs.shape[1]) * rng.uniform(1.0, 5.0, size=(k, 1))
        self.offsets_ = rng.normal(size=k)
        return self

    def transform(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.tanh(xs @ self.weights_.T + self.offsets_)
