"""The diagnosis of a detection: which fault the flagged windows of a record show, and
how big, from the healthy physical fit stored in the model.

:func:`diagnose_detected` is what ``valvewatch detect`` and ``fleet detect`` add to
their summaries. It diagnoses the *record*: all flagged windows together, as one fault
(:func:`~valvewatch.diagnosis.diagnose_record`): a planner asks what is wrong with the
valve, and pooling the runs gives the fit more samples than any one run. The first
flagged run is extended back by one window and the fault's onset is fitted there
(``context=window``), which tells an input offset from a sensor bias. At most
:data:`MAX_WINDOWS` flagged windows (the first ones) are diagnosed, which bounds the
time a long faulty record takes.

When there is nothing to diagnose (no faulty window), or the model holds no healthy
physical fit (a model trained before diagnosis existed, or a valve the physical model
does not describe), or the record's input range differs from the one the fit was made
with, the result has no diagnosis and says why in one line.

With maintenance limits (``limits``, :mod:`._limits`), the result also says for each when
the ramping fault the diagnosis reports reaches it, or that it reports no such ramp.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .._advice import advice, condition_words
from .._errors import ModelFileError, ParameterError
from ..data import Dataset
from ..detection import DetectionResult
from ..model import ValveModel
from ._limits import LimitForecast, Limits, check_limits, forecast_limits

if TYPE_CHECKING:
    from ..diagnosis import Diagnosis, PhysicalFit

__all__ = ["MAX_WINDOWS", "DetectionDiagnosis", "diagnose_detected", "healthy_fit"]

#: Flagged windows diagnosed at most (the first ones of the record).
MAX_WINDOWS = 25


@dataclass(frozen=True, eq=False)
class DetectionDiagnosis:
    """The diagnosis of one detection, or why there is none.

    Attributes
    ----------
    diagnosis : Diagnosis or None
        The ranked hypotheses (None: no diagnosis, see ``note``).
    note : str
        One line: the diagnosis in words (:meth:`Diagnosis.describe`), or why there is
        none.
    windows : int
        Flagged windows diagnosed.
    limits : tuple of LimitForecast
        One per maintenance limit asked for: when the diagnosed ramp reaches it, or why
        there is no such time (empty: no limits asked for).
    """

    diagnosis: Diagnosis | None
    note: str
    windows: int = 0
    limits: tuple[LimitForecast, ...] = ()

    @property
    def top(self) -> dict[str, Any]:
        """``{"fault", "size", "unit"}`` of the top hypothesis (``'unknown'`` when it
        explains the residual no better than unknown); all None without a diagnosis."""
        d = self.diagnosis
        if d is None:
            return {"fault": None, "size": None, "unit": None}
        if d.unknown:
            return {"fault": "unknown", "size": None, "unit": None}
        return {"fault": d.best.fault, "size": d.best.size, "unit": d.best.unit}

    @property
    def condition(self) -> str:
        """The valve's condition in words (:func:`~valvewatch._advice.condition_words`:
        ``'friction rose from 5.0 % to about 10 % of stroke'``); '' without a diagnosis."""
        d, top = self.diagnosis, self.top
        baseline = None if d is None or d.unknown else d.best.baseline
        return condition_words(top["fault"], top["size"], top["unit"], baseline)

    @property
    def action(self) -> str:
        """The recommended action for the top fault kind (:data:`valvewatch._advice.ADVICE`);
        '' without a diagnosis."""
        return advice(self.top["fault"])

    def summary(self) -> dict[str, Any]:
        """The keys ``detect --json`` adds to its summary.

        ``diagnosis``: the ranked list of :meth:`Diagnosis.to_dict` (each ``{"fault",
        "score", "probability", "size", "unit", "interval", "baseline", "onset"}``,
        best first; ``{"fault": "unknown", ...}`` first when no hypothesis explains the
        residual), or None; ``diagnosis_note``: the one line; ``diagnosis_detail``: the
        group of indistinguishable kinds, the test of "unknown", the samples diagnosed
        and the healthy fit, or None; ``diagnosis_condition`` and ``diagnosis_action``:
        the valve's condition in words and the recommended action (None without a
        diagnosis). With limits, ``time_to_limit``: one
        :meth:`LimitForecast.to_dict` per limit, in the order given.
        """
        d = self.diagnosis
        out: dict[str, Any]
        if d is None:
            out = {"diagnosis": None, "diagnosis_note": self.note, "diagnosis_detail": None}
        else:
            skip = ("diagnosis", "description")
            detail = {k: v for k, v in d.summary().items() if k not in skip}
            detail["windows"] = self.windows
            out = {"diagnosis": d.to_dict(), "diagnosis_note": self.note,
                   "diagnosis_detail": detail}  # fmt: skip
        out["diagnosis_condition"] = self.condition or None
        out["diagnosis_action"] = self.action or None
        if self.limits:
            out["time_to_limit"] = [f.to_dict() for f in self.limits]
        return out


def healthy_fit(valve: ValveModel) -> tuple[PhysicalFit | None, str]:
    """The valve model's healthy physical fit, or None and why there is none."""
    stored = valve.physical_fit
    if stored is None:
        why = valve.notes.get("physical_fit")
        return None, (
            "diagnosis unavailable: the model stores no healthy physical fit ("
            + (why or "trained before diagnosis existed; train it again to add one")
            + ")"
        )
    try:
        from ..diagnosis import PhysicalFit

        return PhysicalFit.from_dict(dict(stored)), ""
    except ModelFileError as exc:
        return None, f"diagnosis unavailable: {exc}"


def _same_input(fit: PhysicalFit, rec: Dataset) -> str | None:
    m = rec.input_map
    if (
        m.unit.strip().lower() != "kpa"
        or not np.isclose(m.low, fit.input_low_kpa)
        or not np.isclose(m.high, fit.input_high_kpa)
    ):
        return (
            f"diagnosis unavailable: the record's input is {m.describe()}, the healthy "
            f"physical fit's {fit.input_low_kpa:g}..{fit.input_high_kpa:g} kPa"
        )
    return None


def diagnose_detected(
    valve: ValveModel, rec: Dataset, result: DetectionResult, limits: Limits | None = None
) -> DetectionDiagnosis:
    """Diagnose the flagged windows of ``result`` on the record ``rec`` (see the module notes).

    Parameters
    ----------
    valve : ValveModel
        The model that detected (its ``physical_fit`` is the healthy valve).
    rec : Dataset
        The record detected on (normalised, with its output and segments).
    result : DetectionResult
        The detection.
    limits : mapping of str to float, or iterable of (str, float), optional
        Maintenance limits, fault kind to value (:func:`check_limits`): the result says
        when the diagnosed ramp of each kind reaches its limit.

    Returns
    -------
    DetectionDiagnosis

    Raises
    ------
    ParameterError
        A limit is refused by :func:`check_limits`.
    """
    fit = healthy_fit(valve)[0] if limits else None
    checked = check_limits(limits, fit)
    found = _diagnose(valve, rec, result)
    if not checked:
        return found
    return replace(found, limits=forecast_limits(checked, found.diagnosis, found.note, fit))


def _diagnose(valve: ValveModel, rec: Dataset, result: DetectionResult) -> DetectionDiagnosis:
    faulty = np.asarray(result.faulty, dtype=bool)
    if not faulty.any():
        return DetectionDiagnosis(None, "no diagnosis: no window is faulty")
    fit, why = healthy_fit(valve)
    if fit is None:
        return DetectionDiagnosis(None, why)
    other = _same_input(fit, rec)
    if other is not None:
        return DetectionDiagnosis(None, other)
    from ..diagnosis import diagnose_record  # scipy and numba: only for a faulty record

    idx = np.flatnonzero(faulty)[:MAX_WINDOWS]
    e = result.energies
    windows = [(int(e.start[i]), int(e.end[i])) for i in idx]
    try:
        d = diagnose_record(
            rec.u,
            rec.require_output(),
            float(rec.dt),
            fit,
            windows,
            context=int(result.window),
            segments=rec.segments,
        )
    except ParameterError as exc:
        return DetectionDiagnosis(None, f"no diagnosis: {exc}")
    if d is None:  # pragma: no cover - there are flagged windows
        return DetectionDiagnosis(None, "no diagnosis: no window is faulty")
    more = int(faulty.sum()) - idx.size
    note = d.describe() + (
        f" (from the first {idx.size} faulty windows; {more} more not diagnosed)" if more else ""
    )
    return DetectionDiagnosis(d, note, int(idx.size))
