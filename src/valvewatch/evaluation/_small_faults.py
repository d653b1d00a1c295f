"""Small faults: detection rates of the one-class rule at a fixed false-alarm rate.

Smaller faults than the paper's (friction 5 % -> 6 %, -1 kPa, -2 kPa) with the one-class
rule at 1 % false alarms: detection rates on faulty trials, and the false-alarm rate
measured on fresh healthy trials. Every verdict is the rule's own (``rule.predict``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..detection import DecisionRule, Predictor
from ..valve import FaultSpec
from ._experiments import (
    SMALL_FAULTS,
    TAG_SMALL_FAULTS,
    PaperSetup,
    Progress,
    _check_seed,
    _quiet,
    calibrate_one_class,
    fault_label,
    streams,
)
from ._metrics import Rate, RocCurve, rate, roc_curve
from ._trials import simulate_trials, trial_energies

__all__ = ["SmallFaultRow", "SmallFaultsResult", "small_faults"]


@dataclass(frozen=True)
class SmallFaultRow:
    """Detection rate of one small fault by the one-class rule."""

    fault: FaultSpec
    label: str
    detection: Rate

    def to_dict(self) -> dict[str, Any]:
        return {
            "fault": self.label,
            "fault_kind": self.fault.kind,
            "fault_value": self.fault.value,
            "trials": self.detection.n,
            "detection_rate": self.detection.value,
            "detection_rate_interval": [self.detection.low, self.detection.high],
        }


@dataclass(frozen=True, eq=False)
class SmallFaultsResult:
    """Detection of small faults at a fixed false-alarm rate, and the measured rate."""

    rows: tuple[SmallFaultRow, ...]
    false_alarm: Rate
    one_class: dict[str, Any]
    seed: int
    setup: PaperSetup
    predictor: dict[str, Any]
    elapsed_s: float
    roc: dict[str, RocCurve] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "rows": [r.to_dict() for r in self.rows],
            "false_alarm_check": {
                "healthy_windows": self.false_alarm.n,
                "false_alarms": self.false_alarm.successes,
                "false_alarm_rate": self.false_alarm.value,
                "false_alarm_rate_interval": [self.false_alarm.low, self.false_alarm.high],
                "target": self.one_class.get("false_alarm_rate"),
            },
            "one_class_rule": self.one_class,
            "seed": self.seed,
            "interval": "95 % Wilson",
            "setup": self.setup.describe(),
            "predictor": self.predictor,
            "roc_auc_one_class": {k: v.auc for k, v in self.roc.items()},
            "elapsed_s": self.elapsed_s,
        }


def small_faults(
    predictor: Predictor,
    *,
    setup: PaperSetup = PaperSetup(),
    faults: Sequence[FaultSpec] = SMALL_FAULTS,
    trials: int = 1000,
    calibration_windows: int = 10000,
    healthy_windows: int = 10000,
    false_alarm_rate: float = 0.01,
    statistic: str = "residual",
    confidence: float | None = 0.95,
    seed: int = 0,
    predictor_info: dict[str, Any] | None = None,
    progress: Progress = _quiet,
    rule: DecisionRule | None = None,
) -> SmallFaultsResult:
    """Detection rates of small faults by the one-class rule, and its false-alarm check.

    The rule is calibrated on ``calibration_windows`` healthy trials to
    ``false_alarm_rate``, by default so that the rate holds with probability
    ``confidence = 0.95`` for this calibration set (``None``: on average over calibration
    sets); each fault is scored on ``trials`` faulty trials; the false-alarm rate is
    measured on ``healthy_windows`` fresh healthy trials (>= 2000 recommended).

    A fitted ``rule`` may be given instead (any :class:`DecisionRule`); then nothing is
    calibrated, and the same fresh and faulty trials as for the calibrated rule are
    scored by its ``predict``.
    """
    seed = _check_seed(seed)
    t0 = time.perf_counter()
    gens = streams(seed, 2 + len(faults), TAG_SMALL_FAULTS)
    if rule is None:
        progress(
            f"calibrating the one-class rule on {calibration_windows} healthy trials "
            f"to {100 * false_alarm_rate:g} % false alarms"
        )
        rule = calibrate_one_class(
            predictor,
            setup,
            calibration_windows,
            false_alarm_rate,
            gens[0],
            statistic=statistic,
            confidence=confidence,
        )
    kw = setup.trial_options()
    progress(f"false-alarm check on {healthy_windows} fresh healthy trials")
    fresh = simulate_trials(healthy_windows, 0, None, rng=gens[1], **kw)
    e_fresh = trial_energies(predictor, fresh)
    healthy_scores = rule.score(e_fresh)
    far = rate(rule.predict(e_fresh))
    rows = []
    rocs = {}
    for i, fault in enumerate(faults):
        label = fault_label(fault, setup.params)
        progress(f"{label}: {trials} faulty trials")
        ft = simulate_trials(0, trials, fault, rng=gens[2 + i], **kw)
        e_ft = trial_energies(predictor, ft)
        rows.append(SmallFaultRow(fault, label, rate(rule.predict(e_ft))))
        rocs[label] = roc_curve(healthy_scores, rule.score(e_ft))
    return SmallFaultsResult(
        rows=tuple(rows),
        false_alarm=far,
        one_class=rule.to_dict(),
        seed=seed,
        setup=setup,
        predictor=predictor_info or {},
        elapsed_s=time.perf_counter() - t0,
        roc=rocs,
    )
