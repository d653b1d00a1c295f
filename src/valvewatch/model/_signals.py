"""The fitted predictor's signal shapes and prediction: the bodies behind the
input checks of :meth:`NarxPredictor.fit` and ``predict``, and of ``predict`` and ``score``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ..metrics import fit_percent, predicted
from ._prediction import Network, as_batch, initial_state

if TYPE_CHECKING:
    from ._estimator import NarxPredictor

__all__ = ["Mode", "predict_with", "score_with"]

Mode = Literal["free-run", "one-step"]

#: In ``fit``, a 2-D array of shape (n, k) with k at most this and below n is read as k
#: signal columns of one record (k = 1: the signal itself), not as n records of k samples.
_MAX_COLUMNS = 16


def _one_signal(a: Any, name: str, *, columns: bool) -> Any:
    """``a`` with a single column (n, 1), n > 1, as the signal (n,).

    With ``columns`` (``fit``), a tall and narrow array (n, k), 1 < k <= 16, k < n,
    is k signal columns of one record, inputs the predictor does not take yet: refused.
    Otherwise a 2-D array is a batch of records, one per row. Lists of records are
    checked record by record.
    """
    if isinstance(a, list | tuple) and a and all(np.ndim(x) >= 1 for x in a):
        return [_one_signal(x, name, columns=columns) for x in a]
    arr = np.asarray(a)
    if arr.ndim != 2 or arr.shape[0] <= 1:
        return a
    if arr.shape[1] == 1:
        return arr[:, 0]
    if columns and arr.shape[1] <= _MAX_COLUMNS and arr.shape[1] < arr.shape[0]:
        raise ParameterError(
            f"The '{name}' argument has shape {arr.shape}: {arr.shape[1]} signal columns of "
            "one record. NarxPredictor takes one input and one output signal: give each "
            "as shape (n_samples,) or (n_samples, 1); several records as rows "
            "(n_records, n_samples) or a list of 1-D arrays."
        )
    return a


def predict_with(
    model: NarxPredictor,
    u: ArrayLike,
    y: ArrayLike | None = None,
    *,
    y_init: ArrayLike | None = None,
    mode: Mode = "free-run",
) -> NDArray[np.float64]:
    """The output ``model`` predicts for input ``u`` (see :meth:`NarxPredictor.predict`)."""
    model._require_fitted()
    if mode not in ("free-run", "one-step"):
        raise ParameterError(
            f"The 'mode' parameter of predict must be 'free-run' or 'one-step'. Got {mode!r}."
        )
    u = _one_signal(u, "u", columns=False)
    y = None if y is None else _one_signal(y, "y", columns=False)
    u2, y2, single = as_batch(u, y)
    net = Network(model.orders_, model.scaling_, model.n_sigmoids_, model._members())
    if mode == "one-step":
        if y2 is None:
            raise ParameterError("predict(mode='one-step') needs the measured output 'y'.")
        res = net.one_step(u2, y2)
    else:
        y0 = initial_state(u2, y2, y_init, model.orders_.max_lag, model.scaling_)
        res = net.free_run(u2, y0)
    return res[0] if single else res


def score_with(
    model: NarxPredictor, u: ArrayLike, y: ArrayLike, *, mode: Mode = "free-run"
) -> float:
    """Fit % of ``model``'s prediction over the predicted samples (see ``score``)."""
    ya = np.asarray(y, dtype=np.float64)
    yhat = model.predict(u, ya, mode=mode)
    lag = model.orders_.max_lag
    return fit_percent(predicted(ya, lag), predicted(yhat, lag))
