"""The production path: read one valve's records, train one valve, detect one record.

``valvewatch train`` / ``detect``, ``fleet train`` / ``fleet detect`` and the monitor
call these functions, so the command line, the fleet and the Python API do each job
one way:

- reading a valve's records (:func:`read_valve_record`: several files joined in time
  order, each at least one segment);
- the data mapping a model stores, so that a new record is read as its training
  record was (:func:`data_mapping`, :func:`extra_input_mapping`), its read options
  (:func:`mapped_read_options`) and extra measured inputs (:func:`extra_inputs_for`);
- training one valve from its files (:func:`train_valve_files`: ``train``'s and
  ``fleet train``'s one path, its records read, split and checked by
  :func:`training_records`) or a residual bank (:func:`train_residual_bank`, one
  :class:`Residual` per member: ``train --residual``);
- training one valve (:class:`TrainingSettings`, the one typed object of a training's
  options whose defaults the command's flags and a manifest's empty cells take;
  :func:`train_valve_model`, the checks of a training record in
  :func:`check_training_data` and :func:`check_fit`, its validation part held out by
  :func:`split_training_record`);
- choosing what a record is scored with (:func:`choose_rule`, :class:`RuleChoice`,
  :func:`read_rule_file`) and checking that its windows fit (:func:`check_record_windows`);
- a residual bank beside one record (:func:`detect_bank`, its verdicts combined by
  :func:`bank_windows`);
- predicting one record, segment by segment (:func:`predict_record`,
  :class:`RecordPrediction`);
- detecting on one record (:func:`detect_record` with a
  :class:`~valvewatch.model.ValveModel`), its windows in one schema
  (:data:`WINDOW_TYPES`; :data:`WINDOW_FIELDS`, :data:`WINDOW_COLUMNS` and the store's
  :data:`STORE_COLUMNS` are its views; :data:`VERDICTS`) and one diagnosis
  step (:func:`diagnose_detected`, :func:`healthy_fit`), with maintenance limits on
  ramping faults (:class:`LimitForecast`, :func:`check_limits`, :func:`forecast_limits`);
- routine operating data: the model file's ``routine`` section made at training
  (:func:`routine_section`) and the five verdicts it gives at detection
  (:func:`routine_detector`, :func:`judge_record`, :func:`routine_summary`).

>>> from valvewatch.pipeline import TrainingSettings
>>> TrainingSettings().na, TrainingSettings().average
('auto', 8)
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes

if TYPE_CHECKING:
    from ._bank import bank_windows, detect_bank
    from ._detect import RecordDetection, detect_record, time_axis
    from ._diagnosis import MAX_WINDOWS, DetectionDiagnosis, diagnose_detected, healthy_fit
    from ._limits import LimitForecast, check_limits, forecast_limits
    from ._mapping import (
        data_mapping,
        extra_input_mapping,
        extra_inputs_for,
        mapped_read_options,
    )
    from ._predict import RecordPrediction, predict_record
    from ._records import ValveRecord, read_valve_record
    from ._routine import ROUTINE_VERSION, judge_record, routine_detector, routine_section
    from ._rules import RuleChoice, check_record_windows, choose_rule, read_rule_file
    from ._train_files import (
        MIN_TRAIN_SAMPLES,
        Residual,
        TrainedBank,
        TrainedFiles,
        TrainingRecords,
        train_residual_bank,
        train_valve_files,
        training_minimum_of,
        training_records,
    )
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
        fit_blocks,
        split_training_record,
        training_minimum,
    )
    from ._windows import (
        NOT_JUDGED,
        STORE_COLUMNS,
        VERDICTS,
        WINDOW_COLUMNS,
        WINDOW_FIELDS,
        WINDOW_TYPES,
        routine_summary,
        verdicts,
        window_frame,
        window_rows,
        window_schema,
    )

#: Where each public name lives: a name's module is imported when the name is first
#: used, so ``detect`` on a plain record imports neither the training path (scipy,
#: numba) nor the fleet's record reader (pandas).
_WHERE = {
    "bank_windows": "._bank",
    "detect_bank": "._bank",
    "RecordDetection": "._detect",
    "detect_record": "._detect",
    "time_axis": "._detect",
    "MAX_WINDOWS": "._diagnosis",
    "DetectionDiagnosis": "._diagnosis",
    "diagnose_detected": "._diagnosis",
    "healthy_fit": "._diagnosis",
    "LimitForecast": "._limits",
    "check_limits": "._limits",
    "forecast_limits": "._limits",
    "data_mapping": "._mapping",
    "extra_input_mapping": "._mapping",
    "extra_inputs_for": "._mapping",
    "mapped_read_options": "._mapping",
    "RecordPrediction": "._predict",
    "predict_record": "._predict",
    "ValveRecord": "._records",
    "read_valve_record": "._records",
    "ROUTINE_VERSION": "._routine",
    "judge_record": "._routine",
    "routine_detector": "._routine",
    "routine_section": "._routine",
    "RuleChoice": "._rules",
    "check_record_windows": "._rules",
    "choose_rule": "._rules",
    "read_rule_file": "._rules",
    "MIN_TRAIN_SAMPLES": "._train_files",
    "Residual": "._train_files",
    "TrainedBank": "._train_files",
    "TrainedFiles": "._train_files",
    "TrainingRecords": "._train_files",
    "train_residual_bank": "._train_files",
    "train_valve_files": "._train_files",
    "training_records": "._train_files",
    "training_minimum_of": "._train_files",
    "MIN_PHYSICAL_FIT_PCT": "._training",
    "TrainedValve": "._training",
    "TrainingSettings": "._training",
    "fit_blocks": "._training_data",
    "physical_fit_of": "._training",
    "train_valve_model": "._training",
    "CONSTANT_SPAN": "._training_data",
    "MIN_FIT_PCT": "._training_data",
    "SAMPLES_PER_PARAMETER": "._training_data",
    "FitCheck": "._training_data",
    "TrainingMinimum": "._training_data",
    "check_fit": "._training_data",
    "check_training_data": "._training_data",
    "split_training_record": "._training_data",
    "training_minimum": "._training_data",
    "NOT_JUDGED": "._windows",
    "VERDICTS": "._windows",
    "WINDOW_COLUMNS": "._windows",
    "WINDOW_TYPES": "._windows",
    "STORE_COLUMNS": "._windows",
    "WINDOW_FIELDS": "._windows",
    "routine_summary": "._windows",
    "verdicts": "._windows",
    "window_frame": "._windows",
    "window_rows": "._windows",
    "window_schema": "._windows",
}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)


__all__ = [
    "CONSTANT_SPAN",
    "MAX_WINDOWS",
    "MIN_FIT_PCT",
    "MIN_PHYSICAL_FIT_PCT",
    "MIN_TRAIN_SAMPLES",
    "NOT_JUDGED",
    "ROUTINE_VERSION",
    "SAMPLES_PER_PARAMETER",
    "STORE_COLUMNS",
    "VERDICTS",
    "WINDOW_COLUMNS",
    "WINDOW_FIELDS",
    "WINDOW_TYPES",
    "DetectionDiagnosis",
    "FitCheck",
    "LimitForecast",
    "RecordDetection",
    "RecordPrediction",
    "Residual",
    "RuleChoice",
    "TrainedBank",
    "TrainedFiles",
    "TrainedValve",
    "TrainingMinimum",
    "TrainingRecords",
    "TrainingSettings",
    "ValveRecord",
    "bank_windows",
    "check_fit",
    "check_limits",
    "check_record_windows",
    "check_training_data",
    "choose_rule",
    "data_mapping",
    "detect_bank",
    "detect_record",
    "diagnose_detected",
    "extra_input_mapping",
    "extra_inputs_for",
    "fit_blocks",
    "forecast_limits",
    "healthy_fit",
    "judge_record",
    "mapped_read_options",
    "physical_fit_of",
    "predict_record",
    "read_rule_file",
    "read_valve_record",
    "routine_detector",
    "routine_section",
    "routine_summary",
    "split_training_record",
    "time_axis",
    "train_residual_bank",
    "train_valve_files",
    "train_valve_model",
    "training_minimum",
    "training_minimum_of",
    "training_records",
    "verdicts",
    "window_frame",
    "window_rows",
    "window_schema",
]
