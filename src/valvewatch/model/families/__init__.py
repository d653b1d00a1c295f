"""Basis families of the analysis network: one class per family behind :class:`BasisFamily`.

* ``linear``: the regressors themselves, ``xs_i``.
* ``polynomial``: monomials of total degree 2 and 3 (at most 20 of them).
* ``sinusoid``: ``sin(omega * a . xs + phi)`` with random unit directions ``a``.
* ``gaussian``: fuzzy membership functions, ``exp(-||xs - c||**2 / (2 s**2))``
  with centres drawn from the data.
* ``wavelet``: Mexican-hat wavelets ``(1 - r**2) exp(-r**2 / 2)``,
  ``r = ||xs - c|| / s``.
* ``sigmoid``: ``tanh(a . xs + b)`` with random directions and offsets.

Each family is one module with one class (:mod:`.base` has the protocol);
the table :data:`FAMILY_CLASSES` lists them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .base import BasisFamily
from .gaussian import Gaussian
from .linear import Linear
from .polynomial import Polynomial
from .sigmoid import Sigmoid
from .sinusoid import Sinusoid
from .wavelet import Wavelet

__all__ = [
    "FAMILIES",
    "FAMILY_CLASSES",
    "BasisFamily",
    "Gaussian",
    "Linear",
    "Polynomial",
    "Sigmoid",
    "Sinusoid",
    "Wavelet",
    "family_blocks",
]

#: The families by name, in the order the analysis offers them and draws their
#: random parameters in (a new family is one module and one entry here).
FAMILY_CLASSES: dict[str, type[BasisFamily]] = {
    cls.name: cls for cls in (Linear, Polynomial, Sinusoid, Gaussian, Wavelet, Sigmoid)
}

#: Names of the families, in the order of :data:`FAMILY_CLASSES`.
FAMILIES = tuple(FAMILY_CLASSES)


def family_blocks(
    xs: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    units_per_family: int = 10,
) -> dict[str, NDArray[np.float64]]:
    """Unit outputs of every family on the standardised regressors ``xs``.

    Parameters
    ----------
    xs : ndarray of shape (m, d)
        Standardised regressors (zero mean, unit variance per column).
    rng : numpy.random.Generator
        Source of the random internal parameters, drawn family by family in
        the order of :data:`FAMILIES`.
    units_per_family : int
        Units of the sinusoid, gaussian, wavelet and sigmoid families.

    Returns
    -------
    dict
        Family name to an array of shape (m, n_units), in the order of :data:`FAMILIES`.
    """
    return {
        name: cls(units_per_family).fit_transform(xs, rng) for name, cls in FAMILY_CLASSES.items()
    }
