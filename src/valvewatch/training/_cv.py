"""Model size by cross-validation: the sweep over ``N`` and the rule that picks one."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._errors import check_param

__all__ = ["CVPoint", "choose_n_sigmoids"]


@dataclass(frozen=True)
class CVPoint:
    """Free-run errors of the model with ``n_sigmoids`` units.

    Errors are NRMSE, ``rms(y - yhat) / std(y)``, in free-run over the
    training and the validation records.
    """

    n_sigmoids: int
    train_error: float
    val_error: float

    def as_tuple(self) -> tuple[int, float, float]:
        return (self.n_sigmoids, self.train_error, self.val_error)


def choose_n_sigmoids(curve: Sequence[CVPoint], *, tol: float = 0.05) -> int:
    """Pick ``N`` from a cross-validation curve, balancing training and validation error.

    The paper chooses the size at which training and validation errors are
    equal. Taken literally that needs the two curves to meet, which records
    with different inputs often never do; the exact rule used here is:

    1. ``E*`` is the lowest validation error of the sweep.
    2. The *candidates* are the sizes whose validation error is at most
       ``(1 + tol) * E*`` (as good as the best, within ``tol``).
    3. Among the candidates, return the size whose training and validation
       errors are closest to equal: the smallest relative gap
       ``|E_val - E_train| / E_val``; on a tie, the smaller size.

    A size whose training error has fallen well below its validation error
    (variance: fitting noise) thus loses to a smaller one that validates as
    well, and a size whose errors are equal but large (bias) is never taken.

    Parameters
    ----------
    curve : sequence of CVPoint
        The sweep, any order.
    tol : float
        Relative tolerance of "as good as the best".

    Returns
    -------
    int
        The chosen number of sigmoid units.

    Examples
    --------
    >>> pts = [CVPoint(0, 0.10, 0.10), CVPoint(4, 0.012, 0.0125), CVPoint(8, 0.009, 0.0122)]
    >>> choose_n_sigmoids(pts)
    4
    """
    check_param("choose_n_sigmoids", "curve", len(curve) > 0, "a non-empty sequence", curve)
    check_param("choose_n_sigmoids", "tol", tol >= 0, "a number >= 0", tol)
    pts = sorted(curve, key=lambda p: p.n_sigmoids)
    finite = [p for p in pts if np.isfinite(p.val_error) and np.isfinite(p.train_error)]
    if not finite:
        return pts[0].n_sigmoids
    best = min(p.val_error for p in finite)
    cands = [p for p in finite if p.val_error <= (1.0 + tol) * best]

    def gap(p: CVPoint) -> float:
        return abs(p.val_error - p.train_error) / max(p.val_error, 1e-300)

    return min(cands, key=lambda p: (gap(p), p.n_sigmoids)).n_sigmoids
