"""Diagnosis: which fault, and how big, from the paper's valve model.

:func:`identify_valve` identifies the healthy valve's physical parameters (friction,
stroke time, time constant, input offset) from a record; :func:`diagnose` fits every
fault hypothesis of :data:`HYPOTHESES` to a faulty stretch, starting from those healthy
parameters, and ranks them by an information criterion; :func:`diagnose_record` and
:func:`diagnose_detection` do the same over the windows a detector flagged.
:func:`diagnosis_trials` measures isolation and size estimation on simulated faults.
:func:`signature_features`, :class:`SignatureClassifier` and :func:`merge_groups` isolate
faults by the shape of a residual bank where a physical model is not enough (the DAMADICS
actuator's, see ``valvewatch benchmark damadics --isolation``).
"""

from ._diagnose import (
    Diagnosis,
    Hypothesis,
    diagnose,
    diagnose_detection,
    diagnose_record,
    merge_windows,
)
from ._forward import Candidate, Segment, predict_segments, predict_with_onset
from ._hypotheses import (
    HYPOTHESES,
    HypothesisKind,
    hypothesis_kind,
    hypothesis_kinds,
    hypothesis_unit,
)
from ._identify import PHYSICAL_FIT_VERSION, PhysicalFit, effective_samples, identify_valve
from ._join import join_diagnoses
from ._physical_detector import PhysicalDetector, PhysicalJudgement
from ._signature import (
    SignatureClassifier,
    cross_validated_confusion,
    feature_names,
    merge_groups,
    signature_features,
)
from ._stops import travel_stop_windows
from ._targets import DEFAULT_TARGETS, FaultTarget, HealthyTolerance
from ._time_to_limit import TimeToLimit, time_to_limit
from ._trial_tables import kind_confusion, kind_table
from ._trial_values import TrialCase
from ._trials import (
    DiagnosisTrials,
    TrialValve,
    default_valves,
    diagnosis_trials,
    issue_cases,
    ramp_cases,
)

__all__ = [
    "DEFAULT_TARGETS",
    "HYPOTHESES",
    "PHYSICAL_FIT_VERSION",
    "Candidate",
    "Diagnosis",
    "DiagnosisTrials",
    "FaultTarget",
    "HealthyTolerance",
    "Hypothesis",
    "HypothesisKind",
    "PhysicalDetector",
    "PhysicalFit",
    "PhysicalJudgement",
    "Segment",
    "SignatureClassifier",
    "TimeToLimit",
    "TrialCase",
    "TrialValve",
    "cross_validated_confusion",
    "default_valves",
    "diagnose",
    "diagnose_detection",
    "diagnose_record",
    "diagnosis_trials",
    "effective_samples",
    "feature_names",
    "hypothesis_kind",
    "hypothesis_kinds",
    "hypothesis_unit",
    "identify_valve",
    "issue_cases",
    "join_diagnoses",
    "kind_confusion",
    "kind_table",
    "merge_groups",
    "merge_windows",
    "predict_segments",
    "predict_with_onset",
    "ramp_cases",
    "signature_features",
    "time_to_limit",
    "travel_stop_windows",
]
