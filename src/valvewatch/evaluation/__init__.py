"""Evaluation: the paper's trial protocol, Table 1, small faults, rates with intervals,
and the DAMADICS benchmark (Step I scenarios, Appendix II indices).

The prediction metrics (NRMSE, fit %) are defined once, in :mod:`valvewatch.metrics`,
and re-exported here.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..metrics import fit_percent, nrmse, predicted
    from ._damadics_benchmark import (
        DamadicsBenchmarkResult,
        DamadicsDetector,
        ScenarioResult,
        ScenarioTrace,
        benchmark_damadics,
        scenario_trace,
        train_damadics_detector,
    )
    from ._damadics_indices import (
        DetectionIndices,
        IsolationIndices,
        TimeZones,
        detection_indices,
        diagnosis_accuracy,
        isolation_indices,
        isolation_signals,
    )
    from ._damadics_isolation import DamadicsIsolationResult, IsolationRow, isolate_damadics
    from ._damadics_scenarios import STEP1_SCENARIOS, DamadicsScenario, dgen_inputs, find_scenario
    from ._demo import DEMO_STEPS, DemoDetection, DemoResult, run_demo
    from ._detection_diagnosis import MAX_WINDOWS, DetectionDiagnosis, diagnose_detected
    from ._experiments import (
        PAPER_FAULTS,
        PAPER_SUCCESS,
        SMALL_FAULTS,
        TAG_DEMO,
        Fig3Data,
        Fig5Data,
        PaperSetup,
        calibrate_one_class,
        fault_label,
        fig3_data,
        fig5_data,
        paper_training_records,
        streams,
        train_paper_predictor,
    )
    from ._metrics import Rate, RocCurve, rate, roc_curve, wilson_interval
    from ._residual_bank import (
        BANK_FORMAT,
        BANK_FORMAT_VERSION,
        BankMember,
        ResidualBank,
        is_bank_file,
        load_bank,
    )
    from ._small_faults import SmallFaultRow, SmallFaultsResult, small_faults
    from ._table1 import Table1Result, Table1Row, table1
    from ._train_valve import (
        MIN_PHYSICAL_FIT_PCT,
        TrainedValve,
        TrainingSettings,
        physical_fit_of,
        train_valve_model,
    )
    from ._training_data import (
        CONSTANT_SPAN,
        MIN_FIT_PCT,
        SAMPLES_PER_PARAMETER,
        FitCheck,
        TrainingMinimum,
        check_fit,
        check_training_data,
        training_minimum,
    )
    from ._trials import (
        DEFAULT_NOISE_STD,
        PhysicalPredictor,
        TrialSet,
        random_inputs,
        simulate_trials,
        trial_energies,
    )

#: Where each public name lives: a name's module is imported when the name is first
#: used, so ``from valvewatch.evaluation import diagnose_detected`` does not import
#: scipy or numba (the command line's start-up, see docs/architecture.md).
_WHERE = {
    "fit_percent": "..metrics",
    "nrmse": "..metrics",
    "predicted": "..metrics",
    "DamadicsBenchmarkResult": "._damadics_benchmark",
    "DamadicsDetector": "._damadics_benchmark",
    "ScenarioResult": "._damadics_benchmark",
    "ScenarioTrace": "._damadics_benchmark",
    "benchmark_damadics": "._damadics_benchmark",
    "scenario_trace": "._damadics_benchmark",
    "train_damadics_detector": "._damadics_benchmark",
    "DetectionIndices": "._damadics_indices",
    "IsolationIndices": "._damadics_indices",
    "TimeZones": "._damadics_indices",
    "detection_indices": "._damadics_indices",
    "isolation_indices": "._damadics_indices",
    "diagnosis_accuracy": "._damadics_indices",
    "isolation_signals": "._damadics_indices",
    "DamadicsIsolationResult": "._damadics_isolation",
    "IsolationRow": "._damadics_isolation",
    "isolate_damadics": "._damadics_isolation",
    "STEP1_SCENARIOS": "._damadics_scenarios",
    "DamadicsScenario": "._damadics_scenarios",
    "dgen_inputs": "._damadics_scenarios",
    "find_scenario": "._damadics_scenarios",
    "DEMO_STEPS": "._demo",
    "DemoDetection": "._demo",
    "DemoResult": "._demo",
    "run_demo": "._demo",
    "MAX_WINDOWS": "._detection_diagnosis",
    "DetectionDiagnosis": "._detection_diagnosis",
    "diagnose_detected": "._detection_diagnosis",
    "PAPER_FAULTS": "._experiments",
    "PAPER_SUCCESS": "._experiments",
    "SMALL_FAULTS": "._experiments",
    "TAG_DEMO": "._experiments",
    "Fig3Data": "._experiments",
    "Fig5Data": "._experiments",
    "PaperSetup": "._experiments",
    "calibrate_one_class": "._experiments",
    "fault_label": "._experiments",
    "fig3_data": "._experiments",
    "fig5_data": "._experiments",
    "paper_training_records": "._experiments",
    "streams": "._experiments",
    "train_paper_predictor": "._experiments",
    "Rate": "._metrics",
    "RocCurve": "._metrics",
    "rate": "._metrics",
    "roc_curve": "._metrics",
    "wilson_interval": "._metrics",
    "BANK_FORMAT": "._residual_bank",
    "BANK_FORMAT_VERSION": "._residual_bank",
    "BankMember": "._residual_bank",
    "ResidualBank": "._residual_bank",
    "is_bank_file": "._residual_bank",
    "load_bank": "._residual_bank",
    "SmallFaultRow": "._small_faults",
    "SmallFaultsResult": "._small_faults",
    "small_faults": "._small_faults",
    "Table1Result": "._table1",
    "Table1Row": "._table1",
    "table1": "._table1",
    "MIN_PHYSICAL_FIT_PCT": "._train_valve",
    "TrainedValve": "._train_valve",
    "TrainingSettings": "._train_valve",
    "physical_fit_of": "._train_valve",
    "train_valve_model": "._train_valve",
    "CONSTANT_SPAN": "._training_data",
    "MIN_FIT_PCT": "._training_data",
    "SAMPLES_PER_PARAMETER": "._training_data",
    "FitCheck": "._training_data",
    "TrainingMinimum": "._training_data",
    "check_fit": "._training_data",
    "check_training_data": "._training_data",
    "training_minimum": "._training_data",
    "DEFAULT_NOISE_STD": "._trials",
    "PhysicalPredictor": "._trials",
    "TrialSet": "._trials",
    "random_inputs": "._trials",
    "simulate_trials": "._trials",
    "trial_energies": "._trials",
}


def __getattr__(name: str) -> Any:
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(where, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "BANK_FORMAT",
    "BANK_FORMAT_VERSION",
    "CONSTANT_SPAN",
    "DEFAULT_NOISE_STD",
    "DEMO_STEPS",
    "MAX_WINDOWS",
    "MIN_FIT_PCT",
    "MIN_PHYSICAL_FIT_PCT",
    "PAPER_FAULTS",
    "PAPER_SUCCESS",
    "SAMPLES_PER_PARAMETER",
    "SMALL_FAULTS",
    "STEP1_SCENARIOS",
    "TAG_DEMO",
    "BankMember",
    "DamadicsBenchmarkResult",
    "DamadicsDetector",
    "DamadicsIsolationResult",
    "DamadicsScenario",
    "DemoDetection",
    "DemoResult",
    "DetectionDiagnosis",
    "DetectionIndices",
    "Fig3Data",
    "Fig5Data",
    "FitCheck",
    "IsolationIndices",
    "IsolationRow",
    "PaperSetup",
    "PhysicalPredictor",
    "Rate",
    "ResidualBank",
    "RocCurve",
    "ScenarioResult",
    "ScenarioTrace",
    "SmallFaultRow",
    "SmallFaultsResult",
    "Table1Result",
    "Table1Row",
    "TimeZones",
    "TrainedValve",
    "TrainingMinimum",
    "TrainingSettings",
    "TrialSet",
    "benchmark_damadics",
    "calibrate_one_class",
    "check_fit",
    "check_training_data",
    "detection_indices",
    "dgen_inputs",
    "diagnose_detected",
    "diagnosis_accuracy",
    "fault_label",
    "fig3_data",
    "fig5_data",
    "find_scenario",
    "fit_percent",
    "is_bank_file",
    "isolate_damadics",
    "isolation_indices",
    "isolation_signals",
    "load_bank",
    "nrmse",
    "paper_training_records",
    "physical_fit_of",
    "predicted",
    "random_inputs",
    "rate",
    "roc_curve",
    "run_demo",
    "scenario_trace",
    "simulate_trials",
    "small_faults",
    "streams",
    "table1",
    "train_damadics_detector",
    "train_paper_predictor",
    "train_valve_model",
    "training_minimum",
    "trial_energies",
    "wilson_interval",
]
