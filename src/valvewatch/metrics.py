"""The one definition of each prediction metric (NRMSE, fit %), used across valvewatch.

A leaf module (it imports only numpy), so that every package can use it
without an import circle; :mod:`valvewatch.evaluation` re-exports it.

* NRMSE = ``rms(y - yhat) / std(y)``;
* fit % = ``100 * (1 - ||y - yhat|| / ||y - mean(y)||)``.

Over the same samples the two are tied, ``fit = 100 (1 - NRMSE)`` (up to
rounding), since ``||y - mean(y)|| = sqrt(n) std(y)``. Both are computed over
the samples they are given: to score a free-run prediction, pass the
*predicted* samples, without the initial state the recurrence starts from
(the first ``max_lag`` samples, copies of the measurement; see
:func:`predicted`).

Examples
--------
>>> import numpy as np
>>> y = np.array([0.0, 1.0, 0.0, 1.0])
>>> round(nrmse(y, y + 0.25), 12)
0.5
>>> round(fit_percent(y, y + 0.25), 9)
50.0
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["fit_percent", "nrmse", "predicted"]


def nrmse(y: ArrayLike, yhat: ArrayLike) -> float:
    """Normalised root-mean-square error, ``rms(y - yhat) / std(y)``, over all given samples.

    Parameters
    ----------
    y : array_like
        Measured output (any shape; every element counts).
    yhat : array_like of the shape of ``y``
        Prediction.

    Returns
    -------
    float
        The NRMSE (0 for a perfect prediction; 1 for predicting the mean).
        For a constant ``y`` (``std(y) == 0``) the rms error itself.
    """
    ya = np.asarray(y, dtype=np.float64)
    e = ya - np.asarray(yhat, dtype=np.float64)
    rms = float(np.sqrt(np.mean(e * e)))
    return rms / (float(np.std(ya)) or 1.0)


def fit_percent(y: ArrayLike, yhat: ArrayLike) -> float:
    """Fit %, ``100 * (1 - ||y - yhat|| / ||y - mean(y)||)``, over all given samples.

    Parameters
    ----------
    y : array_like of shape (n,) or (n_records, n)
        Measured output; for several records the mean is each record's own.
    yhat : array_like of the shape of ``y``
        Prediction.

    Returns
    -------
    float
        Fit % (100 for a perfect prediction, 0 for predicting the mean; can be negative).
    """
    ya = np.asarray(y, dtype=np.float64)
    e = ya - np.asarray(yhat, dtype=np.float64)
    c = ya - np.mean(ya, axis=-1, keepdims=True)
    return float(100.0 * (1.0 - float(np.linalg.norm(e)) / max(float(np.linalg.norm(c)), 1e-300)))


def predicted(x: ArrayLike, max_lag: int) -> NDArray[np.float64]:
    """The predicted samples of a free-run record: all but the first ``max_lag`` (last axis)."""
    return np.asarray(x, dtype=np.float64)[..., max_lag:]
