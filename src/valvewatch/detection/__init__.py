"""Fault detection: residual of a free-run predictor, window energies, decision rules.

The paper's Fig. 2: a model of the healthy valve runs in parallel with the valve; the
energies of the input, the output and the residual over windows (160 samples by
default) feed a decision rule that calls each window normal or faulty.

Decision rules
--------------
:class:`SigmoidClassifier`
    The paper's classifier of sigmoid neurons on ``(E_u, E_y, E_r)``; needs labelled
    healthy and faulty windows.
:class:`CommonThreshold`
    One threshold on one energy (the paper: "even a common-threshold classifier would
    have sufficed").
:class:`OneClassThreshold`
    A threshold on the residual energy calibrated on healthy windows only to a chosen
    false-alarm rate with an order-statistic (conformal) guarantee.

:class:`ToleranceThreshold`
    A residual-energy threshold from a model of the healthy residual and of the model's
    error on unseen inputs, whose false-alarm rate holds from a short healthy record
    (the default of ``valvewatch train``).

Every rule registers itself by its ``kind`` (:func:`rule_kinds`, :func:`rule_class`,
:func:`rule_from_dict`); a new rule is one new module of this package with one
:class:`DecisionRule` subclass.

:func:`detect` scores a whole record; :class:`StreamingDetector` does the same sample by
sample. Both take the score and the verdict of each window from the rule
(``rule.score``, ``rule.predict``), and refuse a rule calibrated for another window
length or another predictor (:func:`check_rule_fits`).
"""

from ._base import (
    DecisionRule,
    as_features,
    check_rule_fits,
    rule_class,
    rule_from_dict,
    rule_kinds,
)
from ._calibration import (
    TRAINING_CALIBRATIONS,
    TrainingCalibration,
    calibrate_for_training,
    calibrate_one_class_rule,
    detector_config,
    rule_from_config,
    sample_time_warning,
)
from ._classifier import SigmoidClassifier
from ._detector import (
    RESTARTS,
    DetectionResult,
    NonFiniteEnergyError,
    detect,
    residual_rms_pct,
    windowed_energies,
)
from ._energies import (
    DEFAULT_WINDOW,
    FEATURES,
    WindowEnergies,
    record_energies,
    window_bounds,
    window_energies,
)
from ._envelope import OperatingEnvelope
from ._excitation import ExcitationReport, excitation_report
from ._flow_residual import FLOW_FEATURES, FlowRegression, GivenPrediction
from ._predictor import (
    Predictor,
    extra_inputs_of,
    free_run,
    predictor_signature,
    residual,
    same_predictor,
    start_samples,
)
from ._references import fit_references, surrogate_input
from ._residual_process import ResidualProcess, quadratic_form_quantile
from ._routine import (
    FAULTY,
    NORMAL,
    NOT_ENOUGH_EXCITATION,
    OUTSIDE_ENVELOPE,
    SIGNAL_PROBLEM,
    VERDICTS,
    RoutineWindows,
    judge_windows,
    segment_windows,
)
from ._signal_problems import SignalProblems, find_signal_problems
from ._streaming import FreeRunRequest, StreamingDetector, WindowVerdict, run_steps
from ._thresholds import (
    STATISTICS,
    CommonThreshold,
    ConformalThreshold,
    OneClassThreshold,
    conformal_threshold,
    min_calibration_windows,
)
from ._time_axis import TimeAxis
from ._tolerance import ToleranceThreshold, calibrate_tolerance_rule
from ._window_noise import WindowNoise

__all__ = [
    "DEFAULT_WINDOW",
    "FAULTY",
    "FEATURES",
    "FLOW_FEATURES",
    "NORMAL",
    "NOT_ENOUGH_EXCITATION",
    "OUTSIDE_ENVELOPE",
    "RESTARTS",
    "SIGNAL_PROBLEM",
    "STATISTICS",
    "TRAINING_CALIBRATIONS",
    "VERDICTS",
    "CommonThreshold",
    "ConformalThreshold",
    "DecisionRule",
    "DetectionResult",
    "ExcitationReport",
    "FlowRegression",
    "FreeRunRequest",
    "GivenPrediction",
    "NonFiniteEnergyError",
    "OneClassThreshold",
    "OperatingEnvelope",
    "Predictor",
    "ResidualProcess",
    "RoutineWindows",
    "SigmoidClassifier",
    "SignalProblems",
    "StreamingDetector",
    "TimeAxis",
    "ToleranceThreshold",
    "TrainingCalibration",
    "WindowEnergies",
    "WindowNoise",
    "WindowVerdict",
    "as_features",
    "calibrate_for_training",
    "calibrate_one_class_rule",
    "calibrate_tolerance_rule",
    "check_rule_fits",
    "conformal_threshold",
    "detect",
    "detector_config",
    "excitation_report",
    "extra_inputs_of",
    "find_signal_problems",
    "fit_references",
    "free_run",
    "judge_windows",
    "min_calibration_windows",
    "predictor_signature",
    "quadratic_form_quantile",
    "record_energies",
    "residual",
    "residual_rms_pct",
    "rule_class",
    "rule_from_config",
    "rule_from_dict",
    "rule_kinds",
    "run_steps",
    "same_predictor",
    "sample_time_warning",
    "segment_windows",
    "start_samples",
    "surrogate_input",
    "window_bounds",
    "window_energies",
    "windowed_energies",
]
