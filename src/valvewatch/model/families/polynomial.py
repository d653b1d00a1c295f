"""``polynomial``: monomials of total degree 2 and 3 of the regressors."""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from .base import BasisFamily

__all__ = ["Polynomial"]


class Polynomial(BasisFamily):
    """Monomials ``xs_i xs_j`` then ``xs_i xs_j xs_l`` (``i <= j <= l``), at most ``max_terms``.

    The exponents follow from the number of regressors alone (no ``rng``).

    Parameters
    ----------
    n_units : int
        Ignored (the number of monomials follows from ``d`` and ``max_terms``).
    max_terms : int
        Most monomials, taken in lexicographic order, degree 2 first.
    """

    name = "polynomial"

    def __init__(self, n_units: int = 10, *, max_terms: int = 20) -> None:
        super().__init__(n_units)
        self.max_terms = max_terms

    def fit(self, xs: NDArray[np.float64], rng: np.random.Generator) -> Polynomial:
        d = xs.shape[1]
        combos: list[tuple[int, ...]] = []
        for deg in (2, 3):
            for combo in itertools.combinations_with_replacement(range(d), deg):
                combos.append(combo)
                if len(combos) >= self.max_terms:
                    break
            if len(combos) >= self.max_terms:
                break
        self.terms_ = combos
        return self

    def transform(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.column_stack([np.prod(xs[:, list(c)], axis=1) for c in self.terms_])
