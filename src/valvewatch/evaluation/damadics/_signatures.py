"""The DAMADICS signature classifier, trained on simulated faults of the same actuator.

The training set (:func:`train_signatures`) is a set of fault scenarios like Step I's, on
the same actuator, DGen signals and trained detector, but with other strengths and fresh
noise: every fault kind except f14 at the abrupt strengths :data:`TRAIN_STRENGTHS` and
incipient, ramping to 1 over 900 s (:data:`TRAIN_RAMP_S`). f14 (the chamber-pressure
sensor) changes only Ps', which DGen does not output, so by the physics it is not a
class: it belongs to DGN0 with the fault-free state.

From each record the windows of :data:`~valvewatch.diagnosis.signature_features` (
``window`` s, ending every ``stride`` s in the faulty zone where the detection decision DD
is high: the only windows the isolation ever classifies) are labelled with the record's
fault. A fault kind with fewer than ``min_windows`` such windows over all its records is
*undetectable with these signals* (the detector does not see it) and joins DGN0 too. The
residuals are divided by their healthy rms, measured on the fault-free zones ``[t_on,
t_from)`` of the same records.

The groups come from the classifier's cross-validated confusion (five folds of whole
records): two faults (or groups) merge when the share of one's windows taken for the
other plus the reverse reaches ``merge_level`` (:func:`~valvewatch.diagnosis.merge_groups`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..._errors import ParameterError, check_param
from ...diagnosis import (
    SignatureClassifier,
    cross_validated_confusion,
    feature_names,
    merge_groups,
    signature_features,
)
from ...valve.damadics import DAMADICS_FAULT_KINDS
from ._detector import RESIDUALS, DamadicsDetector
from ._run import ScenarioTrace, run_scenario
from ._scenarios import DamadicsScenario

__all__ = [
    "DEFAULT_MERGE_LEVEL",
    "NOT_CLASSES",
    "SIGNATURE_WINDOW_S",
    "TRAIN_RAMP_S",
    "TRAIN_STRENGTHS",
    "SignatureModel",
    "fit_signatures",
    "normalised_residuals",
    "train_signatures",
    "training_scenarios",
    "training_traces",
]

#: Abrupt strengths of the training faults (off the benchmark's 0.25 / 0.5 / 0.75 grid).
TRAIN_STRENGTHS: tuple[float, ...] = (0.2, 0.4, 0.6, 0.8, 1.0)
#: Development time of the training faults' incipient ramp (to strength 1), s.
TRAIN_RAMP_S = 900.0
#: Samples (s) of a signature window: one period of DGen's CV (0.01 Hz).
SIGNATURE_WINDOW_S = 100
#: Mutual cross-validated confusion at which two classes merge into one group.
DEFAULT_MERGE_LEVEL = 0.3
#: Fault kinds that are not classes by the physics, and why.
NOT_CLASSES: dict[str, str] = {
    "f14": "changes only the chamber pressure Ps', which DGen does not output",
}

Progress = Callable[[int, int, str], None]


def training_scenarios() -> tuple[DamadicsScenario, ...]:
    """The training faults: every kind but those of :data:`NOT_CLASSES`, abrupt and ramped."""
    out: list[DamadicsScenario] = []
    for kind in DAMADICS_FAULT_KINDS:
        if kind in NOT_CLASSES:
            continue
        out.extend(DamadicsScenario(kind, "abrupt", s, 0.0) for s in TRAIN_STRENGTHS)
        out.append(DamadicsScenario(kind, "incipient", 1.0, TRAIN_RAMP_S))
    return tuple(out)


def normalised_residuals(
    trace: ScenarioTrace, rms: dict[str, float]
) -> dict[str, NDArray[np.float64]]:
    """Each residual of the trace divided by its healthy rms (keys of :data:`RESIDUALS`)."""
    return {name: trace.residual(name) / rms[name] for name in RESIDUALS}


def _fault_free_rms(traces: list[ScenarioTrace]) -> dict[str, float]:
    out = {}
    for name in RESIDUALS:
        parts = []
        for tr in traces:
            t, z = tr.record.time_s, tr.scenario.zones
            parts.append(tr.residual(name)[(t >= z.t_on) & (t < z.t_from)])
        r = np.concatenate(parts)
        out[name] = float(np.sqrt(np.mean(r * r)))
    return out


@dataclass(frozen=True, eq=False)
class SignatureModel:
    """The trained signature classifier, its groups and how they were found.

    Attributes
    ----------
    classifier : SignatureClassifier
        Over the fault kinds that are classes.
    groups : tuple of tuples of str
        Elementary diagnoses 1..N-1, each a group of fault kinds isolated together.
    dgn0 : tuple of str
        DGN0: ``'OK'``, the kinds of :data:`NOT_CLASSES` and the kinds undetected in
        training.
    why_dgn0 : dict of str to str
        Why each fault kind of DGN0 is there.
    rms : dict of str to float
        Healthy rms of each residual (the residuals' unit for the features).
    window : int
    classes : tuple of str
        Row and column labels of ``confusion``.
    confusion : ndarray of int
        Cross-validated confusion of the classifier over the fault kinds (windows).
    windows_per_kind : dict of str to int
        Training windows of each kind (DD high in the faulty zone).
    merge_level : float
    seed : int
    seconds : float
    """

    classifier: SignatureClassifier
    groups: tuple[tuple[str, ...], ...]
    dgn0: tuple[str, ...]
    why_dgn0: dict[str, str]
    rms: dict[str, float]
    window: int
    classes: tuple[str, ...]
    confusion: NDArray[np.int64]
    windows_per_kind: dict[str, int]
    merge_level: float
    seed: int
    seconds: float

    @property
    def diagnoses(self) -> tuple[tuple[str, ...], ...]:
        """All elementary diagnoses: DGN0 first, then :attr:`groups`."""
        return (self.dgn0, *self.groups)

    def diagnosis_of(self, fault: str) -> int:
        """Index of the elementary diagnosis holding ``fault`` (0: DGN0)."""
        for i, g in enumerate(self.diagnoses):
            if fault in g:
                return i
        return 0

    @staticmethod
    def name(group: tuple[str, ...]) -> str:
        """``'f1'``, ``'{f2,f3}'``, ``'DGN0'``."""
        if "OK" in group:
            return "DGN0"
        return group[0] if len(group) == 1 else "{" + ",".join(group) + "}"

    def group_proba(self, features: NDArray[np.float64]) -> NDArray[np.float64]:
        """Posterior of each group 1..N-1 (the sum of its kinds'), shape (n, N-1)."""
        p = self.classifier.predict_proba(features)
        cls = self.classifier.classes_
        return np.column_stack([p[:, [cls.index(k) for k in g]].sum(axis=1) for g in self.groups])

    def cv_accuracy(self) -> dict[str, float]:
        """Cross-validated share of each kind's windows classified into its own group."""
        out = {}
        for i, k in enumerate(self.classes):
            g = self.diagnosis_of(k)
            cols = [self.classes.index(m) for m in self.diagnoses[g] if m in self.classes]
            n = int(self.confusion[i].sum())
            out[k] = float(self.confusion[i, cols].sum() / n) if n else float("nan")
        return out

    def to_dict(self) -> dict[str, Any]:
        """The groups, DGN0, the confusion and the training facts, JSON-able."""
        return {
            "classifier": "linear discriminant analysis, shrunk pooled covariance "
            f"(shrinkage {self.classifier.shrinkage:g}), equal priors",
            "features": list(feature_names(RESIDUALS)),
            "window_s": self.window,
            "residual_rms": self.rms,
            "groups": [list(g) for g in self.groups],
            "group_names": [self.name(g) for g in self.diagnoses],
            "dgn0": list(self.dgn0),
            "why_dgn0": self.why_dgn0,
            "merge_level": self.merge_level,
            "classes": list(self.classes),
            "cv_confusion": self.confusion.tolist(),
            "cv_accuracy_in_group": self.cv_accuracy(),
            "windows_per_kind": self.windows_per_kind,
            "training": {
                "strengths": list(TRAIN_STRENGTHS),
                "ramp_s": TRAIN_RAMP_S,
                "scenarios": len(training_scenarios()),
                "seed": self.seed,
            },
            "seconds": self.seconds,
        }


def _windows(
    trace: ScenarioTrace, rms: dict[str, float], window: int, stride: int
) -> NDArray[np.float64]:
    t, z = trace.record.time_s, trace.scenario.zones
    f = signature_features(normalised_residuals(trace, rms), trace.record.cv, window)
    keep = trace.decision & (t >= z.t_from) & (t <= z.t_hor) & ~np.isnan(f[:, 0])
    idx = np.flatnonzero(keep)
    return f[idx[::stride]]


def training_traces(
    detector: DamadicsDetector,
    seed: int,
    progress: Progress | None = None,
    scenarios: Sequence[DamadicsScenario] | None = None,
) -> list[ScenarioTrace]:
    """The detector's traces of the training faults (:func:`training_scenarios`).

    The noise streams are child 2 of ``SeedSequence(seed)``, one per training fault by its
    place in :func:`training_scenarios` (so a subset, ``scenarios``, sees the same noise);
    the benchmark's detector and test scenarios use children 0 and 1, so the training
    faults never share noise with the scenarios they are tested on.
    """
    every = training_scenarios()
    todo = every if scenarios is None else tuple(scenarios)
    if not todo or not all(sc in every for sc in todo):
        raise ParameterError(
            "The 'scenarios' argument of training_traces must be a non-empty subset of "
            "training_scenarios()."
        )
    streams = np.random.SeedSequence(seed).spawn(3)[2].spawn(len(every))
    traces = []
    for i, sc in enumerate(todo):
        if progress is not None:
            progress(i, len(todo), f"training fault {sc.label}")
        rng = np.random.default_rng(streams[every.index(sc)])
        traces.append(run_scenario(detector, sc, rng=rng))
    return traces


def fit_signatures(
    traces: list[ScenarioTrace],
    seed: int,
    *,
    window: int = SIGNATURE_WINDOW_S,
    stride: int = 5,
    min_windows: int = 40,
    merge_level: float = DEFAULT_MERGE_LEVEL,
) -> SignatureModel:
    """Fit the signature classifier to training traces and find the groups.

    Parameters
    ----------
    traces : list of ScenarioTrace
        From :func:`training_traces`.
    seed : int
        Seeds the cross-validation folds.
    window, stride : int
        Samples of a feature window, and the step between training windows.
    min_windows : int
        Fewest training windows for a fault kind to be a class.
    merge_level : float
        See :func:`~valvewatch.diagnosis.merge_groups`.
    """
    check_param("fit_signatures", "min_windows", isinstance(min_windows, int)
                and min_windows >= 2, "an int >= 2", min_windows)  # fmt: skip
    t0 = time.perf_counter()
    rms = _fault_free_rms(traces)
    feats, labels, ids = [], [], []
    for i, tr in enumerate(traces):
        f = _windows(tr, rms, window, stride)
        feats.append(f)
        labels += [tr.scenario.fault] * len(f)
        ids += [i] * len(f)
    trained = {tr.scenario.fault for tr in traces}
    per_kind = {k: labels.count(k) for k in DAMADICS_FAULT_KINDS if k in trained}
    why = dict(NOT_CLASSES)
    for k, n in per_kind.items():
        if n < min_windows:
            why[k] = (
                f"the detector fired in only {n} training windows of it (fewer than "
                f"{min_windows}): its effect on X' and F' is below the residuals' healthy level"
            )
    x = np.vstack(feats)
    keep = np.array([lab not in why for lab in labels])
    lab = [v for v, k in zip(labels, keep, strict=True) if k]
    rid = np.asarray(ids)[keep]
    folds_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
    classes, conf = cross_validated_confusion(x[keep], lab, rid, rng=folds_rng)
    groups = merge_groups(classes, conf, merge_level)
    clf = SignatureClassifier().fit(x[keep], lab)
    dgn0 = ("OK", *[k for k in DAMADICS_FAULT_KINDS if k in why])
    return SignatureModel(
        clf, groups, dgn0, why, rms, window, classes, conf, per_kind, merge_level, seed,
        time.perf_counter() - t0,
    )  # fmt: skip


def train_signatures(
    detector: DamadicsDetector, seed: int, *, progress: Progress | None = None
) -> SignatureModel:
    """:func:`training_traces` then :func:`fit_signatures` with the defaults."""
    return fit_signatures(training_traces(detector, seed, progress), seed)
