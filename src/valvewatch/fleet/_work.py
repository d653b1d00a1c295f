"""The work on one valve: train its model, or score its record with it.

:func:`train_valve` does, for one manifest row, what ``valvewatch train`` does:
read, hold out the last ``val_fraction`` for validation, and train with
:func:`valvewatch.evaluation.train_valve_model` (fit the predictor, calibrate the
detector on the held-out part, check the fit, identify the physical valve). :func:`detect_valve` is
``valvewatch detect`` with the rule stored in the model, giving a table of windows.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .._errors import DataError
from ..data import Dataset, extra_input_signals
from ..detection import detect, rule_from_config, sample_time_warning
from ..diagnosis import PhysicalFit
from ..evaluation import TrainingSettings, diagnose_detected, train_valve_model
from ..model import ExtraInput, NarxPredictor
from ._manifest import ValveRow
from ._record import read_valve_record
from ._status import valve_summary

__all__ = ["WINDOW_COLUMNS", "ValveDetection", "ValveTraining", "detect_valve", "train_valve"]

logger = logging.getLogger(__name__)

#: Columns of a valve's window table, in order (the Parquet schema of ``fleet detect``).
WINDOW_COLUMNS = (
    "window",
    "start",
    "end",
    "start_time_s",
    "end_time_s",
    "start_time",
    "end_time",
    "energy_input",
    "energy_output",
    "energy_residual",
    "score",
    "threshold",
    "ratio",
    "residual_rms_pct",
    "faulty",
)


@dataclass
class ValveTraining:
    """A trained valve: its model (calibrated rule in ``detector_``) and the numbers."""

    model: NarxPredictor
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
            "n_sigmoids": int(self.model.n_sigmoids_),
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
    t = row.train
    rec = read_valve_record(row)
    ds = rec.data
    if t.train_start is not None or t.train_end is not None:
        ds = ds.between(t.train_start, t.train_end)
    settings = TrainingSettings.from_options(t)
    train, val = ds.hold_out(t.val_fraction, settings.min_piece)
    trained = train_valve_model(
        train,
        val,
        settings,
        notes={
            "data": row.files[0] if len(row.files) == 1 else f"{len(row.files)} files",
            "validation_data": None,
            "valve": row.valve,
        },
        source=f"valve {row.valve}",
    )
    model, cal = trained.model, trained.calibration
    fr = model.fit_result_
    assert fr is not None
    if trained.extra is not None:  # the columns and ranges that detect_valve reads with
        st = trained.extra[0]
        fr = model.fit_result_ = fr.with_notes(
            extra_inputs=[
                ExtraInput(c, n, u, r, g).to_dict()
                for c, n, u, r, g in zip(
                    st.columns, st.names, st.units, st.ranges, st.given, strict=True
                )
            ]
        )
    if cal.rule is None:
        raise DataError(f"valve {row.valve}: detector not calibrated: {cal.reason}")
    return ValveTraining(
        model=model,
        samples=ds.n_samples,
        train_samples=train.n_samples,
        validation_samples=val.n_samples,
        validation_fit_pct=float(fr.validation_fit_pct),
        threshold=float(cal.rule.threshold_),
        stable=bool(fr.stable),
        physical=trained.physical,
        physical_note=trained.physical_note,
    )


def _extra_of(row: ValveRow, model: NarxPredictor, ds: Dataset) -> np.ndarray | None:
    """The extra inputs of ``ds`` that ``model`` takes, mapped as in its training."""
    k = int(getattr(model, "n_extra_inputs_", 0))
    if not k:
        return None
    notes = {} if model.fit_result_ is None else model.fit_result_.notes
    stored = notes.get("extra_inputs") or []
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


def _stamps(t: np.ndarray, dated: bool) -> pd.Series:
    if not dated:
        return pd.Series(pd.NaT, index=range(t.size), dtype="datetime64[us, UTC]")
    return pd.Series(pd.to_datetime(np.round(t * 1e6).astype(np.int64), unit="us", utc=True))


def detect_valve(row: ValveRow, model: NarxPredictor) -> ValveDetection:
    """Score the whole record of one valve with its model and the rule stored in it.

    Parameters
    ----------
    row : ValveRow
        The valve (its files and read options; ``start``/``end`` apply).
    model : NarxPredictor
        Its trained model, with a calibrated rule (``detector_``).

    Returns
    -------
    ValveDetection
        Windows with their sample range, time (s, and UTC date-time when the files
        have date-times), energies, score, threshold, ``ratio`` = score / threshold,
        ``residual_rms_pct`` (rms of the residual over the window, % of stroke) and
        verdict; the summary of :func:`valve_summary` plus ``samples`` and ``dt``, and
        the diagnosis of the faulty windows (:func:`valvewatch.evaluation.diagnose_detected`):
        ``diagnosis_fault``, ``diagnosis_size``, ``diagnosis_unit`` of the top hypothesis
        (None without one) and ``diagnosis_note``, the diagnosis in words or why there is
        none.

    Raises
    ------
    DataError
        The model has no calibrated rule, or a file cannot be read.
    """
    stored = getattr(model, "detector_", None)
    if not isinstance(stored, dict):
        raise DataError(f"valve {row.valve}: the model has no calibrated rule; train it again")
    rule, window, restart = rule_from_config(stored)
    rec = read_valve_record(row)
    ds = rec.data
    warning = sample_time_warning(stored, ds.dt)
    y = ds.require_output()
    ev = _extra_of(row, model, ds)
    res = detect(
        model, ds.u, y, rule, window=window, segments=ds.segments, restart=restart, extra=ev
    )
    e = res.energies
    start, end = e.start.astype(np.int64), e.end.astype(np.int64)
    r2 = np.where(np.isfinite(res.residual), res.residual, 0.0) ** 2
    cum = np.concatenate([[0.0], np.cumsum(r2)])
    rms_pct = 100 * np.sqrt((cum[end] - cum[start]) / np.maximum(end - start, 1))
    t0 = rec.time_s[start] if start.size else np.zeros(0)
    t1 = rec.time_s[end - 1] + ds.dt if start.size else np.zeros(0)
    thr = float(res.threshold)
    frame = pd.DataFrame(
        {
            "window": np.arange(start.size, dtype=np.int64),
            "start": start,
            "end": end,
            "start_time_s": t0,
            "end_time_s": t1,
            "start_time": _stamps(t0, rec.dated),
            "end_time": _stamps(t1, rec.dated),
            "energy_input": e.input,
            "energy_output": e.output,
            "energy_residual": e.residual,
            "score": res.score,
            "threshold": np.full(start.size, thr),
            "ratio": res.score / thr if thr > 0 else np.full(start.size, np.nan),
            "residual_rms_pct": rms_pct,
            "faulty": res.faulty.astype(bool),
        },
        columns=list(WINDOW_COLUMNS),
    )
    far = float(stored.get("false_alarm_rate") or row.train.false_alarm_rate)
    summary = valve_summary(res.faulty, res.score, thr, t0, far)
    summary.update(
        samples=int(ds.n_samples),
        dt=float(ds.dt),
        dated=rec.dated,
        record_start_s=float(rec.time_s[0]),
        record_end_s=float(rec.time_s[-1] + ds.dt),
        warning=warning,
    )
    diag = diagnose_detected(model, ds, res)
    summary.update({f"diagnosis_{k}": v for k, v in diag.top.items()})
    summary["diagnosis_note"] = diag.note
    return ValveDetection(frame, summary)
