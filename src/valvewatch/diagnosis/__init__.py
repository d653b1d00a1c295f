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

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes

if TYPE_CHECKING:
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
    from ._segment_judge import SegmentJudge, WindowJudgement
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

# Each name is imported from its module on first use: the routine-data judgement of
# ``detect`` needs the physical detector, not the diagnosis's scipy.stats and
# scipy.optimize, and a record with no faulty window never imports them.
_WHERE = {
    "Candidate": "._forward",
    "DEFAULT_TARGETS": "._targets",
    "Diagnosis": "._diagnose",
    "DiagnosisTrials": "._trials",
    "FaultTarget": "._targets",
    "HYPOTHESES": "._hypotheses",
    "HealthyTolerance": "._targets",
    "Hypothesis": "._diagnose",
    "HypothesisKind": "._hypotheses",
    "PHYSICAL_FIT_VERSION": "._identify",
    "PhysicalDetector": "._physical_detector",
    "PhysicalFit": "._identify",
    "PhysicalJudgement": "._physical_detector",
    "Segment": "._forward",
    "SegmentJudge": "._segment_judge",
    "SignatureClassifier": "._signature",
    "TimeToLimit": "._time_to_limit",
    "TrialCase": "._trial_values",
    "TrialValve": "._trials",
    "WindowJudgement": "._segment_judge",
    "cross_validated_confusion": "._signature",
    "default_valves": "._trials",
    "diagnose": "._diagnose",
    "diagnose_detection": "._diagnose",
    "diagnose_record": "._diagnose",
    "diagnosis_trials": "._trials",
    "effective_samples": "._identify",
    "feature_names": "._signature",
    "hypothesis_kind": "._hypotheses",
    "hypothesis_kinds": "._hypotheses",
    "hypothesis_unit": "._hypotheses",
    "identify_valve": "._identify",
    "issue_cases": "._trials",
    "join_diagnoses": "._join",
    "kind_confusion": "._trial_tables",
    "kind_table": "._trial_tables",
    "merge_groups": "._signature",
    "merge_windows": "._diagnose",
    "predict_segments": "._forward",
    "predict_with_onset": "._forward",
    "ramp_cases": "._trials",
    "signature_features": "._signature",
    "time_to_limit": "._time_to_limit",
    "travel_stop_windows": "._stops",
}
__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)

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
    "SegmentJudge",
    "SignatureClassifier",
    "TimeToLimit",
    "TrialCase",
    "TrialValve",
    "WindowJudgement",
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
