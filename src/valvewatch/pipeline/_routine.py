"""Routine operating data in the product path: the model file's ``routine`` section.

At ``train`` (:func:`routine_section`), when the healthy valve's physical fit is stored (it
explains at least ``MIN_PHYSICAL_FIT_PCT`` of the training output), a
:class:`~valvewatch.diagnosis.PhysicalDetector` is made from that fit on the training
record (its residual's noise model, the operating envelope, the threshold scale) and the
record's :class:`~valvewatch.detection.ExcitationReport` is computed (travel covered,
reversals, standstill, the input's spectrum against the valve's bandwidth, and per fault
kind the share of windows that could show it). Both go into the section as plain JSON::

    "routine": {"kind": "routine", "version": 1,
                "detector": {... PhysicalDetector.to_dict() ...},
                "report": {... ExcitationReport.to_dict() ...}}

At ``detect`` (:func:`judge_record`) the detector judges every window of the record, on
the same bounds as the neural predictor's windows, with one of the five verdicts of
DESIGN.md; only ``faulty`` windows count toward alarms. A model without the section (an
older file, or a valve the physical model does not describe) keeps the neural
predictor's two verdicts.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from .._errors import ModelFileError, ParameterError
from ..data import Dataset
from ..detection import ExcitationReport
from ..diagnosis import PhysicalDetector, PhysicalFit, PhysicalJudgement

__all__ = ["ROUTINE_VERSION", "judge_record", "routine_detector", "routine_section"]

#: Version of the ``routine`` section written.
ROUTINE_VERSION = 1


def routine_section(
    train: Dataset, fit: PhysicalFit, *, window: int, false_alarm_rate: float
) -> tuple[dict[str, Any] | None, ExcitationReport | None, str]:
    """The ``routine`` section for a training record and its healthy physical fit.

    Returns
    -------
    (dict or None, ExcitationReport or None, str)
        The section, the training record's excitation report, and one line saying what
        was stored or why nothing was.
    """
    u, y, dt = train.u, train.require_output(), float(train.dt)
    segs = [(int(a), int(b)) for a, b in train.segments]
    try:
        det = PhysicalDetector.train(
            u, y, dt, segments=segs, fit=fit, window=int(window),
            false_alarm_rate=float(false_alarm_rate),
        )  # fmt: skip
        report = det.report(u, y, dt, segments=segs)
    except ParameterError as exc:
        return None, None, f"no routine-data judgement: {exc}"
    section = {
        "kind": "routine",
        "version": ROUTINE_VERSION,
        "detector": det.to_dict(),
        "report": report.to_dict(),
    }
    return section, report, "routine-data judgement stored (physical residual)"


def routine_detector(section: Any, name: str = "model") -> PhysicalDetector:
    """The detector of a model file's ``routine`` section, every part checked.

    Raises
    ------
    ModelFileError
        Naming the file and the part that is damaged.
    """
    try:
        return PhysicalDetector.from_dict(dict(section)["detector"])
    except (ModelFileError, ParameterError, KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{name}: field 'routine.detector' is invalid: {exc}") from None


def judge_record(
    det: PhysicalDetector,
    rec: Dataset,
    bounds: np.ndarray,
    *,
    window: int,
    step: int | None,
    name: str = "model",
) -> PhysicalJudgement:
    """Every window of ``rec`` judged by ``det``, on the neural windows' ``bounds``.

    Raises
    ------
    ParameterError
        The record's sample time is not the one the detector was trained at.
    ModelFileError
        The windows do not line up with ``bounds`` (never for the same segments).
    """
    segs = [(int(a), int(b)) for a, b in rec.segments]
    j = replace(det, window=int(window)).judge(
        rec.u, rec.require_output(), float(rec.dt), segments=segs, step=step
    )
    got = j.windows.bounds
    if got.shape != np.shape(bounds) or not np.array_equal(got, bounds):
        raise ModelFileError(
            f"{name}: the routine-data windows ({len(got)}) do not line up with the "
            f"predictor's ({len(bounds)})"
        )
    return j
