"""Shared part of the radial families: centres drawn from the data, one width."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np
from numpy.typing import NDArray

from .base import BasisFamily

__all__ = ["Radial"]


class Radial(BasisFamily):
    """Units of ``r2 = ||xs - c||**2 / s**2``; centres ``c`` are data rows, ``s = 0.5 sqrt(d)``.

    Subclasses give the profile ``phi(r2)`` as :meth:`profile`.
    """

    def fit(self, xs: NDArray[np.float64], rng: np.random.Generator) -> Radial:
        m, d = xs.shape
        self.centres_ = xs[rng.choice(m, size=self.n_units, replace=m < self.n_units)]
        self.width_ = 0.5 * np.sqrt(d)
        return self

    def squared_radius(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        """``||xs - c||**2 / s**2`` for every row and centre, shape (m, n_units)."""
        diff = xs[:, None, :] - self.centres_[None, :, :]
        out: NDArray[np.float64] = (diff**2).sum(axis=2) / self.width_**2
        return out

    @abstractmethod
    def profile(self, r2: NDArray[np.float64]) -> NDArray[np.float64]:
        """Unit outputs from the squared scaled radii ``r2`` (m, n_units)."""

    def transform(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.profile(self.squared_radius(xs))
