"""Evaluation: the paper's trial protocol, Table 1, small faults, rates with intervals,
and the DAMADICS benchmark (Step I scenarios, Appendix II indices).

Only experiments live here: the production path (reading a valve's records, training
one valve, detecting one record) is :mod:`valvewatch.pipeline`.

The prediction metrics (NRMSE, fit %) are defined once, in :mod:`valvewatch.metrics`,
and re-exported here.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..metrics import fit_percent, nrmse, predicted
    from ._demo import DEMO_STEPS, DemoDetection, DemoResult, run_demo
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
    from ._small_faults import SmallFaultRow, SmallFaultsResult, small_faults
    from ._table1 import Table1Result, Table1Row, table1
    from ._trials import (
        DEFAULT_NOISE_STD,
        PhysicalPredictor,
        TrialSet,
        random_inputs,
        simulate_trials,
        trial_energies,
    )
    from .damadics import (
        STEP1_SCENARIOS,
        DamadicsBenchmarkResult,
        DamadicsDetector,
        DamadicsIsolationResult,
        DamadicsScenario,
        DetectionIndices,
        IsolationIndices,
        IsolationRow,
        ScenarioResult,
        ScenarioTrace,
        TimeZones,
        benchmark_damadics,
        detection_indices,
        dgen_inputs,
        diagnosis_accuracy,
        find_scenario,
        isolate_damadics,
        isolation_indices,
        isolation_signals,
        scenario_trace,
        train_damadics_detector,
    )

#: Where each public name lives: a name's module is imported when the name is first
#: used, so ``from valvewatch.evaluation import table1`` does not import
#: scipy or numba (the command line's start-up, see docs/architecture.md).
_WHERE = {
    "fit_percent": "..metrics",
    "nrmse": "..metrics",
    "predicted": "..metrics",
    "DamadicsBenchmarkResult": ".damadics",
    "DamadicsDetector": ".damadics",
    "ScenarioResult": ".damadics",
    "ScenarioTrace": ".damadics",
    "benchmark_damadics": ".damadics",
    "scenario_trace": ".damadics",
    "train_damadics_detector": ".damadics",
    "DetectionIndices": ".damadics",
    "IsolationIndices": ".damadics",
    "TimeZones": ".damadics",
    "detection_indices": ".damadics",
    "isolation_indices": ".damadics",
    "diagnosis_accuracy": ".damadics",
    "isolation_signals": ".damadics",
    "DamadicsIsolationResult": ".damadics",
    "IsolationRow": ".damadics",
    "isolate_damadics": ".damadics",
    "STEP1_SCENARIOS": ".damadics",
    "DamadicsScenario": ".damadics",
    "dgen_inputs": ".damadics",
    "find_scenario": ".damadics",
    "DEMO_STEPS": "._demo",
    "DemoDetection": "._demo",
    "DemoResult": "._demo",
    "run_demo": "._demo",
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
    "SmallFaultRow": "._small_faults",
    "SmallFaultsResult": "._small_faults",
    "small_faults": "._small_faults",
    "Table1Result": "._table1",
    "Table1Row": "._table1",
    "table1": "._table1",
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
    "DEFAULT_NOISE_STD",
    "DEMO_STEPS",
    "PAPER_FAULTS",
    "PAPER_SUCCESS",
    "SMALL_FAULTS",
    "STEP1_SCENARIOS",
    "TAG_DEMO",
    "DamadicsBenchmarkResult",
    "DamadicsDetector",
    "DamadicsIsolationResult",
    "DamadicsScenario",
    "DemoDetection",
    "DemoResult",
    "DetectionIndices",
    "Fig3Data",
    "Fig5Data",
    "IsolationIndices",
    "IsolationRow",
    "PaperSetup",
    "PhysicalPredictor",
    "Rate",
    "RocCurve",
    "ScenarioResult",
    "ScenarioTrace",
    "SmallFaultRow",
    "SmallFaultsResult",
    "Table1Result",
    "Table1Row",
    "TimeZones",
    "TrialSet",
    "benchmark_damadics",
    "calibrate_one_class",
    "detection_indices",
    "dgen_inputs",
    "diagnosis_accuracy",
    "fault_label",
    "fig3_data",
    "fig5_data",
    "find_scenario",
    "fit_percent",
    "isolate_damadics",
    "isolation_indices",
    "isolation_signals",
    "nrmse",
    "paper_training_records",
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
    "trial_energies",
    "wilson_interval",
]
