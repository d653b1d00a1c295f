"""The DAMADICS benchmark's results: one row per scenario, and the whole run, with to_dict."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ._indices import DetectionIndices, TimeZones
from ._record import SAMPLE_S
from ._scenarios import DamadicsScenario

__all__ = ["DamadicsBenchmarkResult", "ScenarioResult"]


@dataclass(frozen=True)
class ScenarioResult:
    """The indices of one scenario and which residuals fired.

    Attributes
    ----------
    scenario : DamadicsScenario
    indices : DetectionIndices
    fired : tuple of str
        The residuals whose rule was high at some sample in ``[t_from, t_hor]``.
    seconds : float
        Wall time of the scenario (simulation and detection), s.
    """

    scenario: DamadicsScenario
    indices: DetectionIndices
    fired: tuple[str, ...]
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """One row of the benchmark's JSON table."""
        s = self.scenario
        d: dict[str, Any] = {"fault": s.fault, "mode": s.mode, "strength": s.strength}
        d.update(self.indices.to_dict())
        d.update(
            {
                "t_fd": s.t_fd,
                "t_hor": self.indices.zones.t_hor,
                "residuals_fired": list(self.fired),
            }
        )
        return d


@dataclass(frozen=True)
class DamadicsBenchmarkResult:
    """The 44 scenarios' indices for one actuator and seed.

    Attributes
    ----------
    actuator : str
    seed : int
    false_alarm_rate : float
    window : int
        Samples of the energy window.
    hold : int
        Off-delay of the decision, samples.
    rows : tuple of ScenarioResult
    detector : dict
        The detector's summary (fits, thresholds, combination rule).
    seconds : float
        Wall time of the whole run, s.
    healthy_control : dict, optional
        The detector on a fault-free record as long as the longest scenario (``samples``,
        ``first_alarm_s``: the first time DD is high after ``t_on``, or None;
        ``fraction_high``; ``first_alarm_by_residual``): a detection later than its first
        alarm is not told apart from the healthy actuator's own behaviour.
    """

    actuator: str
    seed: int
    false_alarm_rate: float
    window: int
    hold: int
    rows: tuple[ScenarioResult, ...]
    detector: dict[str, Any]
    seconds: float
    healthy_control: dict[str, Any] | None = None

    def counts(self) -> dict[str, int]:
        """Scenarios run, detected, and with ``r_fd == 0``."""
        return {
            "scenarios": len(self.rows),
            "detected": sum(r.indices.detected for r in self.rows),
            "r_fd_zero": sum(r.indices.r_fd == 0 for r in self.rows),
        }

    def to_dict(self) -> dict[str, Any]:
        """``{"scenarios": [...], "actuator", "seed", ...}`` (times in s)."""
        return {
            "scenarios": [r.to_dict() for r in self.rows],
            "actuator": self.actuator,
            "seed": self.seed,
            "false_alarm_rate": self.false_alarm_rate,
            "window_s": self.window,
            "hold_s": self.hold,
            "sample_time_s": SAMPLE_S,
            "zones": {"t_on": TimeZones().t_on, "t_from": TimeZones().t_from, "t_ov": 600.0},
            "summary": self.counts(),
            "detector": self.detector,
            "seconds": self.seconds,
            **({} if self.healthy_control is None else {"healthy_control": self.healthy_control}),
        }
