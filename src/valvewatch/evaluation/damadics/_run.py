"""One Step I scenario simulated on the detector's actuator, decided on every sample."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._detector import DamadicsDetector
from ._indices import DetectionIndices, detection_indices
from ._record import DgenRecord, dgen_record
from ._scenarios import DamadicsScenario

__all__ = ["ScenarioTrace", "run_scenario"]


@dataclass(frozen=True, eq=False)
class ScenarioTrace:
    """What the detector saw and decided in one scenario, sample by sample (1 s).

    Attributes
    ----------
    scenario : DamadicsScenario
    record : DgenRecord
    prediction : dict of str to ndarray
        Predicted X', and predicted F' over the healthy error's spread (keys of
        :data:`RESIDUALS`).
    score : dict of str to ndarray
        Each residual's window energy ending at each sample (NaN before the first window).
    threshold : dict of str to float
        Each rule's threshold on its energy.
    fired : dict of str to ndarray of bool
        Each rule's decision on each sample.
    decision : ndarray of bool
        The detection decision DD (either rule).
    indices : DetectionIndices
    actuator : str
        The simulated actuator.
    spread : ndarray
        The flow error's healthy standard deviation at each sample (normalised flow).
    """

    scenario: DamadicsScenario
    record: DgenRecord
    prediction: dict[str, NDArray[np.float64]]
    score: dict[str, NDArray[np.float64]]
    threshold: dict[str, float]
    fired: dict[str, NDArray[np.bool_]]
    decision: NDArray[np.bool_]
    indices: DetectionIndices
    actuator: str
    spread: NDArray[np.float64]

    def residual(self, name: str) -> NDArray[np.float64]:
        """The residual ``name``: X' - X_hat ('x'), or (F' - F_hat) / spread ('flow')."""
        meas = self.record.x if name == "x" else self.record.flow / self.spread
        return meas - self.prediction[name]


def run_scenario(
    detector: DamadicsDetector,
    scenario: DamadicsScenario,
    *,
    rng: np.random.Generator | int | None = None,
) -> ScenarioTrace:
    """Simulate one Step I scenario on the detector's actuator and decide on every sample.

    Parameters
    ----------
    detector : DamadicsDetector
    scenario : DamadicsScenario
    rng : numpy.random.Generator, int or None
        Source of the scenario's measurement noise.

    Returns
    -------
    ScenarioTrace
    """
    rec = dgen_record(
        scenario.n_samples,
        actuator=detector.actuator,
        fault=scenario.actuator_fault(),
        rng=rng,
    )
    pred, score, fired, dd = detector.decide(rec)
    idx = detection_indices(dd, rec.time_s, scenario.zones, rec.strength)
    thr = {k: float(r.threshold_) for k, r in detector.rules.items()}
    sd = detector.flow.spread(detector.flow.predict(rec.x, rec.p1, rec.p2))
    return ScenarioTrace(scenario, rec, pred, score, thr, fired, dd, idx, detector.actuator, sd)
