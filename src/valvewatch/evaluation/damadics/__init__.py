"""The DAMADICS actuator benchmark: the Step I scenarios, their records, the detector
trained for them, the Appendix II indices, and fault isolation.

``_scenarios`` holds Table 29 (the Step I scenarios, from the fault table of
:mod:`valvewatch.valve.damadics`) and the DGen inputs; ``_record`` a scenario's simulated
record; ``_detector`` and ``_training`` the benchmark's detector and its training;
``_run`` one scenario judged; ``_indices`` the detection and isolation indices;
``_results`` and ``_benchmark`` the whole benchmark; ``_signatures``, ``_physical`` and
``_isolation`` which fault it was; ``_checks`` the shared argument checks.

A name's module is imported when the name is first used, as in
:mod:`valvewatch.evaluation`.
"""

from typing import TYPE_CHECKING

from ..._lazy import lazy_attributes

if TYPE_CHECKING:
    from ._benchmark import (
        DamadicsBenchmarkResult,
        DamadicsDetector,
        ScenarioResult,
        ScenarioTrace,
        benchmark_damadics,
        scenario_trace,
        train_damadics_detector,
    )
    from ._detector import DEFAULT_FALSE_ALARM_RATE, DEFAULT_HOLD_S, DEFAULT_WINDOW_S, RESIDUALS
    from ._indices import (
        DetectionIndices,
        IsolationIndices,
        TimeZones,
        detection_indices,
        diagnosis_accuracy,
        isolation_indices,
        isolation_signals,
    )
    from ._isolation import DamadicsIsolationResult, IsolationRow, isolate_damadics
    from ._scenarios import STEP1_SCENARIOS, DamadicsScenario, dgen_inputs, find_scenario

#: Where each public name lives (imported on first use).
_WHERE = {
    "DamadicsBenchmarkResult": "._benchmark",
    "DamadicsDetector": "._benchmark",
    "ScenarioResult": "._benchmark",
    "ScenarioTrace": "._benchmark",
    "benchmark_damadics": "._benchmark",
    "scenario_trace": "._benchmark",
    "train_damadics_detector": "._benchmark",
    "DEFAULT_FALSE_ALARM_RATE": "._detector",
    "DEFAULT_HOLD_S": "._detector",
    "DEFAULT_WINDOW_S": "._detector",
    "RESIDUALS": "._detector",
    "DetectionIndices": "._indices",
    "IsolationIndices": "._indices",
    "TimeZones": "._indices",
    "detection_indices": "._indices",
    "isolation_indices": "._indices",
    "diagnosis_accuracy": "._indices",
    "isolation_signals": "._indices",
    "DamadicsIsolationResult": "._isolation",
    "IsolationRow": "._isolation",
    "isolate_damadics": "._isolation",
    "STEP1_SCENARIOS": "._scenarios",
    "DamadicsScenario": "._scenarios",
    "dgen_inputs": "._scenarios",
    "DgenRecord": "._record",
    "dgen_record": "._record",
    "find_scenario": "._scenarios",
}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)


__all__ = [
    "DEFAULT_FALSE_ALARM_RATE",
    "DEFAULT_HOLD_S",
    "DEFAULT_WINDOW_S",
    "RESIDUALS",
    "STEP1_SCENARIOS",
    "DamadicsBenchmarkResult",
    "DamadicsDetector",
    "DamadicsIsolationResult",
    "DamadicsScenario",
    "DetectionIndices",
    "DgenRecord",
    "IsolationIndices",
    "IsolationRow",
    "ScenarioResult",
    "ScenarioTrace",
    "TimeZones",
    "benchmark_damadics",
    "detection_indices",
    "dgen_inputs",
    "dgen_record",
    "diagnosis_accuracy",
    "find_scenario",
    "isolate_damadics",
    "isolation_indices",
    "isolation_signals",
    "scenario_trace",
    "train_damadics_detector",
]
