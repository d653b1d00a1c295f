"""The protocol every basis family of the analysis network follows, and the family registry.

A family turns standardised regressors ``xs`` (m, d) into a block of unit
outputs (m, n_units). Its internal parameters (exponents, frequencies,
centres, widths, directions) are fixed by :meth:`BasisFamily.fit` from the
data and an ``rng``; only the output weights are fitted in the analysis step.

Adding a family is one module in this folder (a subclass of
:class:`BasisFamily` with a unique ``name``) and its entry in the table
``FAMILY_CLASSES`` of ``__init__.py``, whose order is the order the analysis
step offers the families and draws their random parameters in.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

__all__ = ["BasisFamily", "unit_directions"]


class BasisFamily(ABC):
    """One family of hidden units: fixed internal parameters, fitted output weights.

    Parameters
    ----------
    n_units : int
        Units of the family (``linear`` and ``polynomial``, whose size follows
        from the number of regressors, ignore it).
    """

    #: Name of the family in the analysis table and the model file.
    name: ClassVar[str]

    def __init__(self, n_units: int = 10) -> None:
        self.n_units = n_units

    @abstractmethod
    def fit(self, xs: NDArray[np.float64], rng: np.random.Generator) -> BasisFamily:
        """Fix the internal parameters from the standardised regressors ``xs`` (m, d)."""

    @abstractmethod
    def transform(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Unit outputs on ``xs`` (m, d), shape (m, n_units)."""

    def fit_transform(
        self, xs: NDArray[np.float64], rng: np.random.Generator
    ) -> NDArray[np.float64]:
        """:meth:`fit`, then :meth:`transform` on the same ``xs``."""
        return self.fit(xs, rng).transform(xs)


def unit_directions(g: np.random.Generator, n: int, d: int) -> NDArray[np.float64]:
    """``n`` random unit vectors in ``d`` dimensions (rows), isotropic."""
    a = g.normal(size=(n, d))
    return a / np.linalg.norm(a, axis=1, keepdims=True)
