"""Detecting on one record with a valve model: what ``detect`` and ``fleet detect`` both do.

:func:`detect_record` takes a :class:`~valvewatch.model.ValveModel` and a normalised
record, takes the rule stored in the model (or the one given), runs the predictor
beside the record (:func:`valvewatch.detection.detect`), refuses a verdict when any
window's energy or score is not finite (the model is damaged or unfit for the
record), and diagnoses the flagged windows from the model's healthy physical fit
(:func:`diagnose_detected`), and, given maintenance limits, says when the ramping
fault it reports reaches each. The result carries the detection, its windows in the one
schema (:mod:`._windows`), the summary and the diagnosis.

When the model has a ``routine`` section (:mod:`._routine`) and its stored rule is used,
every window's verdict is the routine-data judgement's, one of the five of DESIGN.md:
``normal``, ``faulty``, ``not enough excitation``, ``outside the trained envelope``,
``signal problem``. The result's ``faulty`` (and so the record's alarm, its NE 107 status
and the diagnosis) is then the ``faulty`` verdict only, and the summary counts the
windows that could not be judged, by reason. Without the section the verdicts are the
rule's, ``normal`` or ``faulty``, exactly as before.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._errors import ModelFileError, ParameterError
from ..data import Dataset
from ..detection import (
    DecisionRule,
    DetectionResult,
    NonFiniteEnergyError,
    TimeAxis,
    detect,
    sample_time_warning,
)
from ..model import ValveModel
from ._diagnosis import DetectionDiagnosis, diagnose_detected, healthy_fit
from ._limits import Limits, check_limits
from ._windows import routine_summary, window_rows

if TYPE_CHECKING:  # the physical model (scipy, numba) only for a model with the section
    from ..diagnosis import PhysicalJudgement

__all__ = ["RecordDetection", "detect_record", "time_axis"]


def time_axis(rec: Dataset) -> TimeAxis:
    """The record's time axis: date-times when the file had them, the whole record's start."""
    assert rec.time_s is not None
    r = rec.report
    origin = r.time_start if r is not None and r.time_kind.startswith("datetime") else None
    first = r.time_first_s if r is not None else None
    return TimeAxis(rec.time_s, rec.dt, origin=origin, first_s=first)


@dataclass(frozen=True, eq=False)
class RecordDetection:
    """One record judged by one valve model.

    Attributes
    ----------
    result : DetectionResult
        Residual, energies, scores and verdicts.
    diagnosis : DetectionDiagnosis
        The diagnosis of the flagged windows, or why there is none.
    warning : str or None
        The record's sample time differs from the one the rule was calibrated at.
    routine : PhysicalJudgement or None
        The routine-data judgement of the same windows (None: the rule's two verdicts);
        with it ``result.faulty`` is its ``faulty`` verdict.
    """

    result: DetectionResult
    diagnosis: DetectionDiagnosis
    warning: str | None = None
    routine: PhysicalJudgement | None = None

    @property
    def verdicts(self) -> tuple[str, ...] | None:
        """The routine-data verdict of every window (None without the judgement)."""
        return None if self.routine is None else self.routine.windows.verdict

    def windows(self) -> list[dict[str, Any]]:
        """The windows in the one schema (``detect --json``'s keys, with ``verdict``)."""
        return window_rows(self.result, self.verdicts)

    def summary(self) -> dict[str, Any]:
        """The detection's summary (``detect --json``'s), with the diagnosis and, with the
        routine-data judgement, its verdict counts (``routine``)."""
        out = {**self.result.summary(), **self.diagnosis.summary()}
        if self.routine is not None:
            out["routine"] = routine_summary(self.routine.summary())
        return out


def _non_finite(model: str, data: str, count: int, start: int, end: int) -> ModelFileError:
    return ModelFileError(
        f"{model}: gives non-finite residual energies or scores on {data} "
        f"({count} windows, the first at samples {start}..{end}); the model file is damaged "
        "(its scaling or weights) or unfit for this record, and no verdict is given"
    )


def detect_record(
    valve: ValveModel,
    rec: Dataset,
    *,
    rule: DecisionRule | None = None,
    window: int | None = None,
    restart: str | None = None,
    step: int | None = None,
    extra: NDArray[np.float64] | None = None,
    on_time_axis: bool = True,
    names: tuple[str, str] = ("model", "record"),
    routine: bool = False,
    limits: Limits | None = None,
    signals: bool = True,
) -> RecordDetection:
    """Judge every window of ``rec`` with ``valve`` (see the module notes).

    Parameters
    ----------
    valve : ValveModel
        The model (not a bank); its stored rule unless ``rule`` is given.
    rec : Dataset
        The normalised record, with its output and segments.
    rule : DecisionRule, optional
        A rule to use instead of the stored one (then ``window`` and ``restart`` default
        to 160 samples and ``'segment'``).
    window, restart : optional
        The window and restart mode (default: as calibrated).
    step : int, optional
        Samples between window starts (default: the window).
    extra : ndarray of shape (n_samples, n_extra), optional
        The extra measured inputs the model takes, mapped as in its training.
    on_time_axis : bool
        Count window indices in the whole record and give wall-clock times (``detect``);
        False counts the record's samples only (the fleet's window tables).
    names : (str, str)
        How errors name the model and the record.
    routine : bool
        Give the routine-data verdicts when the model has a ``routine`` section
        (``detect`` with the stored rule); False: the rule's two verdicts. A record at
        another sample time than the training's gets the rule's verdicts and a warning.
    limits : mapping of str to float, or iterable of (str, float), optional
        Maintenance limits, fault kind to value in the kind's unit (``{"friction":
        20.0}``: 20 % of stroke): the diagnosis says when the ramp it reports of each
        kind reaches its limit (:mod:`valvewatch.pipeline._limits`).
    signals : bool
        Keep the prediction and residual of every sample (the neural predictor's and the
        routine judgement's), as a plot needs; False keeps per-window results only, which
        for a long record is most of the memory (the free run goes block by block either
        way, with the same numbers).

    Raises
    ------
    ModelFileError
        The model has no calibrated rule (and none is given), or gives non-finite
        energies on the record.
    ParameterError
        A limit names no fault kind, is not a finite number or is the healthy value;
        raised before any work.
    """
    checked = check_limits(limits, healthy_fit(valve)[0]) if limits else ()
    if rule is None:
        rule, window, restart = valve.rule(window=window, restart=restart)
    window = int(window or 160)
    restart = restart or "segment"
    axis = time_axis(rec) if on_time_axis else None
    try:
        res = detect(
            valve.network,
            rec.u,
            rec.require_output(),
            rule,
            window=window,
            step=step,
            segments=rec.segments,
            restart=restart,
            time=axis,
            extra=extra,
            keep_signals=signals,
        )
    except NonFiniteEnergyError as exc:
        a, b = exc.window[0], exc.window[1] - 1
        if axis is not None:
            a, b = int(axis.index(a)), int(axis.index(b))
        raise _non_finite(*names, exc.count, a, b + 1) from None
    ok = np.isfinite(res.score)
    if not ok.all():
        w = res.windows()[int(np.flatnonzero(~ok)[0])]
        raise _non_finite(*names, int((~ok).sum()), w["start"], w["end"])
    warning = sample_time_warning(dict(valve.detector or {}), rec.dt)
    judged = None
    if routine and valve.routine is not None:
        from ._routine import judge_record, routine_detector

        det = routine_detector(valve.routine, names[0])
        e = res.energies
        bounds = np.stack([e.start, e.end], axis=1).astype(np.int64).reshape(-1, 2)
        try:
            judged = judge_record(det, rec, bounds, window=window, step=step, name=names[0])
        except ParameterError as exc:
            note = f"no routine-data verdicts (the rule's two are given): {exc}"
            warning = note if warning is None else f"{warning}; {note}"
        else:
            res = replace(res, faulty=judged.windows.faulty)
            if not signals:
                judged = replace(judged, residual=np.zeros(0), prediction=np.zeros(0))
    return RecordDetection(res, diagnose_detected(valve, rec, res, checked), warning, judged)
