"""One way to turn the public ``rng`` argument into a generator."""

from __future__ import annotations

import numpy as np

from ._errors import ParameterError

RngLike = np.random.Generator | int | None

__all__ = ["RngLike", "as_generator"]


def as_generator(rng: RngLike) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` for ``rng``.

    ``None`` gives a fresh generator seeded from the operating system, an
    integer seeds a new generator, and a generator is returned unchanged.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, int | np.integer) and not isinstance(rng, bool):
        if rng < 0:
            raise ParameterError(f"The 'rng' seed must be a non-negative integer. Got {rng}.")
        return np.random.default_rng(int(rng))
    raise ParameterError(
        f"The 'rng' argument must be a numpy Generator, an integer seed or None. Got {rng!r}."
    )
