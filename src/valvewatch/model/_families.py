"""Basis families of the analysis network.

Every family turns standardised regressors ``xs`` (m, d) into a block of unit
outputs (m, n_units). Internal parameters (exponents, frequencies, centres,
widths, directions) are fixed when the block is built, from the data and an
``rng``; only the output weights are fitted in the analysis step.

* ``linear``: the regressors themselves, ``xs_i``.
* ``polynomial``: monomials of total degree 2 and 3 (at most ``max_poly`` of them).
* ``sinusoid``: ``sin(omega * a . xs + phi)`` with random unit directions ``a``.
* ``gaussian``: fuzzy membership functions, ``exp(-||xs - c||**2 / (2 s**2))``
  with centres drawn from the data.
* ``wavelet``: Mexican-hat wavelets ``(1 - r**2) exp(-r**2 / 2)``,
  ``r = ||xs - c|| / s``.
* ``sigmoid``: ``tanh(a . xs + b)`` with random directions and offsets.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

__all__ = ["FAMILIES", "family_blocks"]

FAMILIES = ("linear", "polynomial", "sinusoid", "gaussian", "wavelet", "sigmoid")


def _unit_directions(g: np.random.Generator, n: int, d: int) -> NDArray[np.float64]:
    a = g.normal(size=(n, d))
    return a / np.linalg.norm(a, axis=1, keepdims=True)


def family_blocks(
    xs: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    units_per_family: int = 10,
    max_poly: int = 20,
) -> dict[str, NDArray[np.float64]]:
    """Unit outputs of every family on the standardised regressors ``xs``.

    Parameters
    ----------
    xs : ndarray of shape (m, d)
        Standardised regressors (zero mean, unit variance per column).
    rng : numpy.random.Generator
        Source of the random internal parameters.
    units_per_family : int
        Units of the sinusoid, gaussian, wavelet and sigmoid families.
    max_poly : int
        Most monomials in the polynomial family.

    Returns
    -------
    dict
        Family name to an array of shape (m, n_units).
    """
    m, d = xs.shape
    k = units_per_family
    out: dict[str, NDArray[np.float64]] = {"linear": xs.copy()}

    cols = []
    for deg in (2, 3):
        for combo in itertools.combinations_with_replacement(range(d), deg):
            cols.append(np.prod(xs[:, list(combo)], axis=1))
            if len(cols) >= max_poly:
                break
        if len(cols) >= max_poly:
            break
    out["polynomial"] = np.column_stack(cols)

    a = _unit_directions(rng, k, d)
    omega = rng.uniform(0.5, 3.0, size=k)
    phase = rng.uniform(0.0, 2 * np.pi, size=k)
    out["sinusoid"] = np.sin((xs @ a.T) * omega + phase)

    centres = xs[rng.choice(m, size=k, replace=m < k)]
    width = 0.5 * np.sqrt(d)
    r2 = ((xs[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2) / width**2
    out["gaussian"] = np.exp(-0.5 * r2)

    centres = xs[rng.choice(m, size=k, replace=m < k)]
    r2 = ((xs[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2) / width**2
    out["wavelet"] = (1.0 - r2) * np.exp(-0.5 * r2)

    a = _unit_directions(rng, k, d) * rng.uniform(1.0, 5.0, size=(k, 1))
    b = rng.normal(size=k)
    out["sigmoid"] = np.tanh(xs @ a.T + b)
    return out
