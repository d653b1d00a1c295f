"""The DAMADICS detector: two residuals (stem position, flow), two rules and the decision DD.

What the residuals are and how the rules combine is described in
:mod:`valvewatch.evaluation.damadics._benchmark`; the detector is trained and calibrated
by :func:`~valvewatch.evaluation.train_damadics_detector`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...detection import FlowRegression, GivenPrediction, OneClassThreshold, Predictor, detect
from ...model import NarxPredictor
from ._record import DgenRecord

__all__ = [
    "DEFAULT_FALSE_ALARM_RATE",
    "DEFAULT_HOLD_S",
    "DEFAULT_WINDOW_S",
    "RESIDUALS",
    "DamadicsDetector",
    "off_delay",
    "position_inputs",
    "pressure_features",
]

#: Fraction of healthy windows in which the combined decision may fire.
DEFAULT_FALSE_ALARM_RATE = 2e-4
#: Samples (s at 1 s) of the sliding energy window.
DEFAULT_WINDOW_S = 60
#: Samples (s at 1 s) for which the decision stays high after the last firing (off-delay).
DEFAULT_HOLD_S = 120
#: The residuals of the bank: stem position and flow.
RESIDUALS: tuple[str, ...] = ("x", "flow")


@dataclass(frozen=True, eq=False)
class DamadicsDetector:
    """The trained bank: X' from CV (NARX) and the pressures, F' from X', P1', P2', two rules.

    Attributes
    ----------
    actuator : str
    narx : NarxPredictor
        X' from CV, free-run.
    pressure_coef : ndarray of shape (5,)
        The position prediction's pressure term, on :func:`pressure_features`.
    flow : FlowRegression
    rules : dict of str to OneClassThreshold
        One rule per residual, each at ``false_alarm_rate / 2``.
    window : int
        Samples of the sliding energy window.
    false_alarm_rate : float
        The overall rate the two rules share.
    hold : int
        Off-delay of the decision DD, samples (see :func:`off_delay`; 0: none).
    summary : dict
        Fits and thresholds, JSON-able.
    """

    actuator: str
    narx: NarxPredictor
    pressure_coef: NDArray[np.float64]
    flow: FlowRegression
    rules: dict[str, OneClassThreshold]
    window: int
    false_alarm_rate: float
    hold: int = 0
    summary: dict[str, Any] = field(default_factory=dict)

    def predict_x(self, rec: DgenRecord) -> NDArray[np.float64]:
        """Predicted X': the NARX free run from CV and the measured pressures (started
        from the first measured X') plus the linear pressure term."""
        lag = self.narx.max_lag_
        xhat = self.narx.predict(rec.cv, y_init=rec.x[:lag], extra=position_inputs(rec))
        return xhat + pressure_features(rec.p1, rec.p2) @ self.pressure_coef

    def decide(
        self, rec: DgenRecord
    ) -> tuple[
        dict[str, NDArray[np.float64]],
        dict[str, NDArray[np.float64]],
        dict[str, NDArray[np.bool_]],
        NDArray[np.bool_],
    ]:
        """Predictions, window energies, per-rule decisions and DD on every sample."""
        n = rec.time_s.size
        fhat = self.flow.predict(rec.x, rec.p1, rec.p2)
        sd = self.flow.spread(fhat)
        pairs: dict[str, tuple[Predictor, NDArray[np.float64], NDArray[np.float64]]] = {
            "x": (GivenPrediction("position"), self.predict_x(rec), rec.x),
            "flow": (GivenPrediction("flow / spread"), fhat / sd, rec.flow / sd),
        }
        pred: dict[str, NDArray[np.float64]] = {}
        score: dict[str, NDArray[np.float64]] = {}
        fired: dict[str, NDArray[np.bool_]] = {}
        for name, (model, u, y) in pairs.items():
            res = detect(model, u, y, self.rules[name], window=self.window, step=1)
            last = res.energies.end - 1
            s = np.full(n, np.nan)
            s[last] = res.score
            f = np.zeros(n, dtype=bool)
            f[last] = res.faulty
            pred[name] = res.prediction
            score[name] = s
            fired[name] = f
        dd = off_delay(np.logical_or.reduce([fired[k] for k in RESIDUALS]), self.hold)
        return pred, score, fired, dd


def position_inputs(rec: DgenRecord) -> NDArray[np.float64]:
    """The position predictor's extra measured inputs ``(P1', P2')``, shape ``(n, 2)``."""
    return np.ascontiguousarray(np.column_stack([rec.p1, rec.p2]))


def pressure_features(p1: NDArray[np.float64], p2: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(1, P1'[k], P2'[k], P1'[k-1], P2'[k-1])``, shape ``(n, 5)`` (``k - 1`` held at 0).

    The regressors of the position residual's pressure term: the flow force on the plug
    moves the stem with ``P1 - P2`` and the positioner corrects it within a sample or two.
    """
    a1 = np.concatenate(([p1[0]], p1[:-1]))
    a2 = np.concatenate(([p2[0]], p2[:-1]))
    return np.column_stack([np.ones_like(p1), p1, p2, a1, a2])


def off_delay(fired: NDArray[np.bool_], hold: int) -> NDArray[np.bool_]:
    """The decision held high for ``hold`` samples after the last firing (an alarm off-delay).

    ``out[k] = any(fired[k - hold .. k])``; ``hold = 0`` returns ``fired`` unchanged.

    Examples
    --------
    >>> off_delay(np.array([0, 1, 0, 0, 0, 1, 0], dtype=bool), 2).astype(int).tolist()
    [0, 1, 1, 1, 0, 1, 1]
    """
    f = np.asarray(fired, dtype=bool)
    if hold <= 0:
        return f.copy()
    c = np.concatenate(([0], np.cumsum(f, dtype=np.int64)))
    k = np.arange(f.size)
    lo = np.maximum(k - hold, 0)
    return (c[k + 1] - c[lo]) > 0
