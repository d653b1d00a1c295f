"""The work on one valve: train its model, or score its record with it.

:func:`train_valve` does, for one manifest row, what ``valvewatch train`` does, with
the same function (:func:`valvewatch.pipeline.train_valve_files`): read the files in
time order, hold out the last ``val_fraction`` for validation, check the records, fit
the predictor, calibrate the detector on the held-out part, check the fit, identify
the physical valve and store the data mapping, with the row's
:class:`~valvewatch.pipeline.TrainingSettings`. :func:`detect_valve` is
``valvewatch detect`` with the rule stored in the model
(:func:`valvewatch.pipeline.detect_record`), giving a table of windows in the one
window schema (:data:`valvewatch.pipeline.WINDOW_COLUMNS`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .._errors import DataError
from ..data import Dataset, extra_input_signals
from ..diagnosis import PhysicalFit
from ..model import ValveModel
from ..pipeline import (
    WINDOW_COLUMNS,
    RecordDetection,
    ValveRecord,
    detect_record,
    extra_input_mapping,
    read_valve_record,
    routine_summary,
    train_valve_files,
    window_frame,
)
from ._manifest import ValveRow
from ._status import valve_summary

__all__ = ["WINDOW_COLUMNS", "ValveDetection", "ValveTraining", "detect_valve", "train_valve"]

logger = logging.getLogger(__name__)


def _record_of(row: ValveRow) -> ValveRecord:
    return read_valve_record(row.files, row.read, valve=row.valve)


@dataclass
class ValveTraining:
    """A trained valve: its model (with its calibrated rule) and the numbers."""

    model: ValveModel
    samples: int
    train_samples: int
    validation_samples: int
    validation_fit_pct: float
    threshold: float
    stable: bool
    physical: PhysicalFit | None = None
    physical_note: str = ""

    def summary(self) -> dict[str, Any]:
        p = self.physical
        return {
            "samples": self.samples,
            "train_samples": self.train_samples,
            "validation_samples": self.validation_samples,
            "validation_fit_pct": self.validation_fit_pct,
            "threshold": self.threshold,
            "n_sigmoids": int(self.model.network.n_sigmoids_),
            "stable": self.stable,
            "friction_pct": None if p is None else 100 * p.friction,
            "stroke_time_s": None if p is None else p.stroke_time_s,
            "time_constant_s": None if p is None else p.time_constant_s,
            "offset_kpa": None if p is None else p.offset_kpa,
            "physical_note": self.physical_note,
        }


def train_valve(row: ValveRow) -> ValveTraining:
    """Train and calibrate the model of one valve, as ``valvewatch train`` would.

    Parameters
    ----------
    row : ValveRow
        The valve: its files, read options and training options (the span
        ``train_start``..``train_end`` of its record; the last ``val_fraction`` of that
        span is held out for validation and the detector's calibration).

    Returns
    -------
    ValveTraining

    Raises
    ------
    DataError
        The files cannot be read, hold too few samples, or the held-out part is too
        short to calibrate the detector at the asked false-alarm rate.
    """
    done = train_valve_files(
        row.files,
        row.read,
        row.train,
        in_time_order=True,
        name=row.valve,
        notes={
            "data": row.files[0] if len(row.files) == 1 else f"{len(row.files)} files",
            "validation_data": None,
            "valve": row.valve,
        },
    )
    trained, recs = done.trained, done.records
    model, cal = trained.predictor, trained.calibration
    fr = model.fit_result_
    assert fr is not None
    if trained.extra is not None:  # the columns and ranges that detect_valve reads with
        st = trained.extra[0]
        fr = model.fit_result_ = fr.with_notes(
            extra_inputs=[e.to_dict() for e in extra_input_mapping(st)]
        )
    if cal.rule is None:
        raise DataError(f"valve {row.valve}: detector not calibrated: {cal.reason}")
    return ValveTraining(
        model=trained.model,
        samples=recs.samples,
        train_samples=recs.train.n_samples,
        validation_samples=recs.validation.n_samples,
        validation_fit_pct=float(fr.validation_fit_pct),
        threshold=float(cal.rule.threshold_),
        stable=bool(fr.stable),
        physical=trained.physical,
        physical_note=trained.physical_note,
    )


def _extra_of(row: ValveRow, valve: ValveModel, ds: Dataset) -> np.ndarray | None:
    """The extra inputs of ``ds`` that ``valve`` takes, mapped as in its training."""
    k = int(valve.network.n_extra_inputs_)
    if not k:
        return None
    stored = valve.notes.get("extra_inputs") or []
    cols = list(row.train.extra_input_col) or [e["column"] for e in stored]
    if len(cols) != k or len(stored) != k:
        raise DataError(
            f"valve {row.valve}: the model takes {k} extra input(s) and does not record them "
            "all; train it again with this manifest"
        )
    ranges = [tuple(e["range"]) for e in stored]
    given = [bool(e["range_given"]) for e in stored]
    return extra_input_signals(ds, cols, ranges, given=given).values


@dataclass
class ValveDetection:
    """A scored valve: one row per window (:data:`WINDOW_COLUMNS`) and its summary."""

    windows: pd.DataFrame
    summary: dict[str, Any]


def detect_valve(row: ValveRow, valve: ValveModel) -> ValveDetection:
    """Score the whole record of one valve with its model and the rule stored in it.

    Parameters
    ----------
    row : ValveRow
        The valve (its files and read options; ``start``/``end`` apply).
    valve : ValveModel
        Its trained model, with a calibrated rule.

    Returns
    -------
    ValveDetection
        Windows in the one schema (:data:`WINDOW_COLUMNS`: sample range, time (s, and
        UTC date-time when the files have date-times), energies, score, threshold,
        ``ratio`` = score / threshold, ``residual_rms_pct``, ``faulty`` and ``verdict``:
        with the model's routine section the routine-data verdicts, as ``detect`` gives
        them); the summary of :func:`valve_summary` plus ``samples`` and ``dt``,
        ``not_judged`` and ``judged_fraction`` (the windows not judged, and the share
        judged), and the
        diagnosis of the faulty windows (:func:`valvewatch.pipeline.diagnose_detected`):
        ``diagnosis_fault``, ``diagnosis_size``, ``diagnosis_unit`` of the top hypothesis
        (None without one; the size is the fault's size at the last faulty windows),
        ``diagnosis_note``, the diagnosis in words or why there is none, and
        ``diagnosis_onset_time_s``, when the diagnosed fault began (fitted from the data
        around the first faulty windows; None without a diagnosis or without an onset).

    Raises
    ------
    DataError
        The model has no calibrated rule, or a file cannot be read.
    """
    if valve.is_bank or not valve.has_rule:
        raise DataError(f"valve {row.valve}: the model has no calibrated rule; train it again")
    rec = _record_of(row)
    ds = rec.data
    found = detect_record(
        valve,
        ds,
        extra=_extra_of(row, valve, ds),
        on_time_axis=False,
        names=(f"valve {row.valve}: the model", row.files[0]),
        routine=True,
    )
    res = found.result
    frame = window_frame(res, rec.time_s, rec.dated, float(ds.dt), found.verdicts)
    thr = float(res.threshold)
    t0 = frame["start_time_s"].to_numpy()
    far = float(valve.false_alarm_rate or row.train.false_alarm_rate)
    summary = valve_summary(res.faulty, res.score, thr, t0, far)
    summary.update(
        samples=int(ds.n_samples),
        dt=float(ds.dt),
        dated=rec.dated,
        record_start_s=float(rec.time_s[0]),
        record_end_s=float(rec.time_s[-1] + ds.dt),
        warning=found.warning,
    )
    summary.update({f"diagnosis_{k}": v for k, v in found.diagnosis.top.items()})
    summary.update(_judged(found))
    summary["diagnosis_note"] = found.diagnosis.note
    summary["diagnosis_onset_time_s"] = _onset_time(found.diagnosis.diagnosis, rec.time_s)
    return ValveDetection(frame, summary)


def _judged(found: RecordDetection) -> dict[str, Any]:
    """``not_judged`` (windows whose verdict says why they were not judged) and
    ``judged_fraction``: all windows judged without the model's routine section."""
    if found.routine is None:
        return {"not_judged": 0, "judged_fraction": 1.0}
    s = routine_summary(found.routine.summary())
    return {"not_judged": int(s["not_judged"]), "judged_fraction": float(s["judged_fraction"])}


def _onset_time(d: Any, time_s: np.ndarray) -> float | None:
    """The record's time (s) at the top hypothesis's fitted onset, or None."""
    if d is None or d.unknown or d.best.onset is None:
        return None
    k = int(d.best.onset)
    return float(time_s[k]) if 0 <= k < time_s.size else None
