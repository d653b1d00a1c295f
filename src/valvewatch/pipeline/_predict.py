"""What the healthy valve would do for a record's input: its model run segment by segment.

:func:`predict_record` is ``valvewatch predict``'s work: each contiguous segment of the
record longer than the model's largest lag is predicted on its own (free run from its
first measured positions, or one step ahead), and the fit is scored over the samples
after each predicted segment's start.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ..metrics import fit_percent

if TYPE_CHECKING:
    from ..data import Dataset
    from ..model import ValveModel

__all__ = ["RecordPrediction", "predict_record"]


@dataclass(frozen=True)
class RecordPrediction:
    """A record's prediction.

    Attributes
    ----------
    predicted : ndarray of shape (n_samples,)
        Predicted position, normalised 0..1 of stroke; NaN in the segments not predicted.
    scored : ndarray of bool, shape (n_samples,)
        The samples the fit is scored on: those of predicted segments after their first
        ``lag`` samples (which start the model).
    lag : int
        The model's largest lag, samples.
    predicted_segments : int
        Segments predicted; the others are no longer than ``lag``.
    fit_pct : float or None
        Fit, %, of the prediction to the measured position over ``scored``; None for a
        record without the output.
    """

    predicted: NDArray[np.float64]
    scored: NDArray[np.bool_]
    lag: int
    predicted_segments: int
    fit_pct: float | None


def predict_record(
    valve: ValveModel,
    rec: Dataset,
    *,
    mode: Literal["free-run", "one-step"] = "free-run",
    extra: NDArray[np.float64] | None = None,
    name: str | None = None,
) -> RecordPrediction:
    """Predict ``rec`` with ``valve``'s network, each contiguous segment on its own.

    Parameters
    ----------
    valve : ValveModel
        The trained model (not a residual bank).
    rec : Dataset
        The normalised record; ``mode="one-step"`` needs its output.
    mode : {"free-run", "one-step"}
        ``"free-run"`` (parallel: the model's own past predictions) or ``"one-step"``
        (the measured past positions).
    extra : ndarray of shape (n_samples, n_extra) or None
        The extra measured inputs of a multi-input model, normalised as in training.
    name : str or None
        The record's file, for messages (default: its source).

    Raises
    ------
    DataError
        No segment is longer than the samples that start the model.
    """
    model = valve.network
    lag = int(model.max_lag_)
    pred = np.full(rec.n_samples, np.nan)
    scored = np.zeros(rec.n_samples, dtype=bool)
    done = 0
    for a, b in rec.segments:
        if b - a <= lag:
            continue
        y = None if rec.y is None else rec.y[a:b]
        ex = None if extra is None else extra[a:b]
        pred[a:b] = model.predict(rec.u[a:b], y, mode=mode, extra=ex)
        scored[a + lag : b] = True
        done += 1
    if not done:
        raise DataError(
            f"{rec.source if name is None else name}: no segment is longer than the {lag} "
            "samples that start the model"
        )
    fit = None if rec.y is None else float(fit_percent(rec.y[scored], pred[scored]))
    return RecordPrediction(pred, scored, lag, done, fit)
