"""The paper's Table 1: its three faults, three decision rules, success rates.

For each fault (friction 5 % -> 10 %, -5 kPa and -8 kPa input offsets) ``trials`` scored
trials, half normal, half faulty, each a 160-sample band-limited random record. The
paper's sigmoid classifier and the common threshold are trained per fault on *separate*
labelled trials; the one-class rule is calibrated on separate healthy trials only. Every
verdict is the rule's own (``rule.predict``). Success rate = correct verdicts / trials.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..detection import CommonThreshold, DecisionRule, Predictor, SigmoidClassifier
from ..valve import FaultSpec
from ._experiments import (
    PAPER_FAULTS,
    PAPER_SUCCESS,
    TAG_TABLE1,
    PaperSetup,
    Progress,
    _check_seed,
    _check_trials,
    _quiet,
    calibrate_one_class,
    fault_label,
    streams,
)
from ._metrics import Rate, RocCurve, rate, roc_curve
from ._trials import simulate_trials, trial_energies

__all__ = ["Table1Result", "Table1Row", "table1"]


@dataclass(frozen=True)
class Table1Row:
    """One fault of Table 1: success rates of the three rules on the same scored trials."""

    fault: FaultSpec
    label: str
    trials: int
    classifier: Rate
    one_class: Rate
    threshold: Rate
    paper: float
    one_class_detection: Rate
    one_class_false_alarm: Rate

    def to_dict(self) -> dict[str, Any]:
        return {
            "fault": self.label,
            "fault_kind": self.fault.kind,
            "fault_value": self.fault.value,
            "trials": self.trials,
            "success_rate": self.classifier.value,
            "success_rate_interval": [self.classifier.low, self.classifier.high],
            "one_class_success_rate": self.one_class.value,
            "one_class_success_rate_interval": [self.one_class.low, self.one_class.high],
            "threshold_success_rate": self.threshold.value,
            "threshold_success_rate_interval": [self.threshold.low, self.threshold.high],
            "paper_success_rate": self.paper,
            "one_class_detection_rate": self.one_class_detection.value,
            "one_class_false_alarm_rate": self.one_class_false_alarm.value,
        }


@dataclass(frozen=True, eq=False)
class Table1Result:
    """The reproduced Table 1 and everything needed to trust it."""

    rows: tuple[Table1Row, ...]
    seed: int
    setup: PaperSetup
    train_trials: int
    one_class: dict[str, Any]
    predictor: dict[str, Any]
    roc: dict[str, RocCurve]
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "rows": [r.to_dict() for r in self.rows],
            "seed": self.seed,
            "success_rate_is": "correct verdicts / trials, half normal and half faulty; "
            "success_rate is the paper's sigmoid classifier",
            "interval": "95 % Wilson",
            "classifier_training_trials_per_fault": self.train_trials,
            "one_class_rule": self.one_class,
            "setup": self.setup.describe(),
            "predictor": self.predictor,
            "roc_auc_one_class": {k: v.auc for k, v in self.roc.items()},
            "elapsed_s": self.elapsed_s,
        }


def table1(
    predictor: Predictor,
    *,
    setup: PaperSetup = PaperSetup(),
    faults: Sequence[FaultSpec] = PAPER_FAULTS,
    trials: int = 100,
    train_trials: int = 200,
    calibration_windows: int = 5000,
    false_alarm_rate: float = 0.001,
    statistic: str = "residual",
    seed: int = 0,
    predictor_info: dict[str, Any] | None = None,
    progress: Progress = _quiet,
) -> Table1Result:
    """The paper's Table 1 protocol with a given (trained) predictor.

    Parameters
    ----------
    predictor : Predictor
        Model of the healthy valve, e.g. from :func:`train_paper_predictor`.
    setup : PaperSetup
        The simulated plant.
    faults : sequence of FaultSpec
        Faults, one row each (default the paper's three).
    trials : int
        Scored trials per fault, half normal, half faulty (paper: 100).
    train_trials : int
        Labelled trials per fault (half faulty) on which the classifier and the common
        threshold are trained; never scored.
    calibration_windows : int
        Healthy trials on which the one-class rule is calibrated (shared by all faults).
    false_alarm_rate : float
        Rate the one-class rule is calibrated to. Default 0.1 %: the paper's faults are
        large, and at 1 % false alarms the success rate on a balanced set could not exceed
        about 99.5 %.
    statistic : str
        Statistic of the one-class rule ('residual' or 'normalised').
    seed : int
        Seed of all the trials (recorded).
    predictor_info : dict, optional
        Description of the predictor to record with the result.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    Table1Result
    """
    seed = _check_seed(seed)
    trials = _check_trials(trials)
    train_trials = _check_trials(train_trials, "train_trials")
    t0 = time.perf_counter()
    gens = streams(seed, 1 + 2 * len(faults), TAG_TABLE1)
    progress(f"calibrating the one-class rule on {calibration_windows} healthy trials")
    oc = calibrate_one_class(
        predictor, setup, calibration_windows, false_alarm_rate, gens[0], statistic=statistic
    )
    rows = []
    rocs: dict[str, RocCurve] = {}
    for i, (fault, paper) in enumerate(zip(faults, _paper_numbers(faults), strict=True)):
        label = fault_label(fault, setup.params)
        progress(f"{label}: {train_trials} training trials, {trials} scored trials")
        g = (gens[1 + 2 * i], gens[2 + 2 * i])
        sizes = (train_trials, trials)
        row, rocs[label] = _table1_row(predictor, setup, fault, label, paper, oc, g, seed, sizes)
        rows.append(row)
    elapsed = time.perf_counter() - t0
    return Table1Result(
        rows=tuple(rows),
        seed=seed,
        setup=setup,
        train_trials=train_trials,
        one_class=oc.to_dict(),
        predictor=predictor_info or {},
        roc=rocs,
        elapsed_s=elapsed,
    )


def _table1_row(
    predictor: Predictor,
    setup: PaperSetup,
    fault: FaultSpec,
    label: str,
    paper: float,
    oc: DecisionRule,
    gens: tuple[np.random.Generator, np.random.Generator],
    seed: int,
    sizes: tuple[int, int],
) -> tuple[Table1Row, RocCurve]:
    """One row: train the classifier and the common threshold, score the three rules."""
    kw = setup.trial_options()
    train_trials, trials = sizes
    half = train_trials // 2
    tr = simulate_trials(half, half, fault, rng=gens[0], **kw)
    e_tr = trial_energies(predictor, tr)
    clf = SigmoidClassifier(rng=seed).fit(e_tr, tr.faulty)
    thr = CommonThreshold().fit(e_tr, tr.faulty)
    half = trials // 2
    sc = simulate_trials(half, half, fault, rng=gens[1], **kw)
    e_sc = trial_energies(predictor, sc)
    truth = sc.faulty
    oc_verdict = oc.predict(e_sc)
    s = oc.score(e_sc)
    row = Table1Row(
        fault=fault,
        label=label,
        trials=trials,
        classifier=rate(clf.predict(e_sc) == truth),
        one_class=rate(oc_verdict == truth),
        threshold=rate(thr.predict(e_sc) == truth),
        paper=paper,
        one_class_detection=rate(oc_verdict[truth]),
        one_class_false_alarm=rate(oc_verdict[~truth]),
    )
    return row, roc_curve(s[~truth], s[truth])


def _paper_numbers(faults: Sequence[FaultSpec]) -> list[float]:
    out = []
    for f in faults:
        match = [p for pf, p in zip(PAPER_FAULTS, PAPER_SUCCESS, strict=True) if pf == f]
        out.append(match[0] if match else float("nan"))
    return out
