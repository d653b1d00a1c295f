"""The production path: read one valve's records, train one valve, detect one record.

``valvewatch train`` / ``detect``, ``fleet train`` / ``fleet detect`` and the monitor
call these functions, so the command line, the fleet and the Python API do each job
one way:

- reading a valve's records (:func:`read_valve_record`: several files joined in time
  order, each at least one segment);
- training one valve (:class:`TrainingSettings`, the one typed object of a training's
  options whose defaults the command's flags and a manifest's empty cells take;
  :func:`train_valve_model`, the checks of a training record in
  :func:`check_training_data` and :func:`check_fit`);
- detecting on one record (:func:`detect_record` with a
  :class:`~valvewatch.model.ValveModel`), its windows in one schema
  (:data:`WINDOW_FIELDS`, :data:`WINDOW_COLUMNS`, :data:`VERDICTS`) and one diagnosis
  step (:func:`diagnose_detected`, :func:`healthy_fit`).

>>> from valvewatch.pipeline import TrainingSettings
>>> TrainingSettings().na, TrainingSettings().average
('auto', 8)
"""

from ._detect import RecordDetection, detect_record, time_axis
from ._diagnosis import MAX_WINDOWS, DetectionDiagnosis, diagnose_detected, healthy_fit
from ._records import ValveRecord, read_valve_record
from ._training import (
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
from ._windows import VERDICTS, WINDOW_COLUMNS, WINDOW_FIELDS, verdicts, window_frame, window_rows

__all__ = [
    "CONSTANT_SPAN",
    "MAX_WINDOWS",
    "MIN_FIT_PCT",
    "MIN_PHYSICAL_FIT_PCT",
    "SAMPLES_PER_PARAMETER",
    "VERDICTS",
    "WINDOW_COLUMNS",
    "WINDOW_FIELDS",
    "DetectionDiagnosis",
    "FitCheck",
    "RecordDetection",
    "TrainedValve",
    "TrainingMinimum",
    "TrainingSettings",
    "ValveRecord",
    "check_fit",
    "check_training_data",
    "detect_record",
    "diagnose_detected",
    "healthy_fit",
    "physical_fit_of",
    "read_valve_record",
    "time_axis",
    "train_valve_model",
    "training_minimum",
    "verdicts",
    "window_frame",
    "window_rows",
]
