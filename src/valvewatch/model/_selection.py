"""The statistic that ranks networks for detection: the tail of healthy window energies.

A network can reach a low validation NRMSE and still leave a few windows of large
residual energy: the one-class rule's threshold sits in that tail, so the tail, not the
mean, decides which faults are found.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["SELECTIONS", "window_energy_quantile"]

#: The criteria by which the final fits are ranked (``NarxPredictor(selection=...)``).
SELECTIONS = ("nrmse", "detection")


def window_energy_quantile(
    r: NDArray[np.float64],
    starts: NDArray[np.int64],
    stops: NDArray[np.int64],
    window: int,
    quantile: float,
) -> float:
    """Quantile of the energies ``sum r^2`` of every ``window``-sample sliding window.

    Windows lie inside one segment ``r[starts[s]:stops[s]]``; NaN when no
    segment holds a whole window.

    Examples
    --------
    >>> r = np.array([0.0, 1.0, 0.0, 2.0])
    >>> float(window_energy_quantile(r, np.array([0]), np.array([4]), 2, 1.0))
    4.0
    """
    energies = []
    for a, b in zip(starts, stops, strict=True):
        if b - a < window:
            continue
        c = np.concatenate(([0.0], np.cumsum(r[a:b] ** 2)))
        energies.append(c[window:] - c[:-window])
    if not energies:
        return float("nan")
    return float(np.quantile(np.concatenate(energies), quantile))
