"""The diagnosis of a detection: which fault the flagged windows of a record show, and
how big, from the healthy physical fit stored in the model.

:func:`diagnose_detected` is what ``valvewatch detect`` and ``fleet detect`` add to
their summaries. It diagnoses the *record*: all flagged windows together, as one fault
(:func:`~valvewatch.diagnosis.diagnose_record`): a planner asks what is wrong with the
valve, and pooling the runs gives the fit more samples than any one run. The first
flagged run is extended back by one window and the fault's onset is fitted there
(``context=window``), which tells an input offset from a sensor bias. At most
:data:`MAX_WINDOWS` flagged windows at each end of the record are diagnosed, which bounds
the time a long faulty record takes: the first ones (where the fault began: its onset and
kind) and, when there are more, the latest ones (its size now), fitted apart and ranked
together (:func:`~valvewatch.diagnosis.join_diagnoses`): a fault that grew for hours and
then stayed is reported at the size it has reached, not at the size of its first hour.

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

#: Flagged windows diagnosed at most at each end of the record (the first and the last).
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
    from ..diagnosis import diagnose_record, join_diagnoses  # scipy and numba: when faulty

    flagged = np.flatnonzero(faulty)
    idx = flagged[:MAX_WINDOWS]
    late = flagged[max(MAX_WINDOWS, flagged.size - MAX_WINDOWS) :]
    e = result.energies

    def diagnosed(which: np.ndarray, context: int) -> Diagnosis | None:
        return diagnose_record(
            rec.u,
            rec.require_output(),
            float(rec.dt),
            fit,
            [(int(e.start[i]), int(e.end[i])) for i in which],
            context=context,
            segments=rec.segments,
        )

    def apart(
        first: np.ndarray, then: np.ndarray, d_first: Diagnosis | None = None
    ) -> tuple[Diagnosis, Diagnosis] | None:
        """Two stretches diagnosed apart (the onset fitted in the first) and joined, as
        (the first's diagnosis, the joined one); None if either has none."""
        d_first = diagnosed(first, int(result.window)) if d_first is None else d_first
        d_then = diagnosed(then, 0)
        if d_first is None or d_then is None:
            return None
        return d_first, join_diagnoses(d_first, d_then)

    joined, split = False, 0
    try:
        d = diagnosed(idx, int(result.window))
        if d is not None and late.size and not _touching(e, idx[-1], late[0]):
            both = apart(idx, late, d)
            if both is not None:
                (early, d), joined = both, True
        elif d is not None and d.unknown:
            pool = flagged[: idx.size + late.size]  # one run of flagged windows, or all
            found = _split(pool, apart)
            if found is not None:
                early, d, split = *found[1:], found[0]
                idx = pool
    except ParameterError as exc:
        return DetectionDiagnosis(None, f"no diagnosis: {exc}")
    if d is None:  # pragma: no cover - there are flagged windows
        return DetectionDiagnosis(None, "no diagnosis: no window is faulty")
    n = idx.size + (late.size if joined else 0)
    more = int(faulty.sum()) - n
    if joined:
        between = f"; {more} between not diagnosed" if more else ""
        note = _growth(early, d, rec) + (
            f" (from the first {idx.size} and the last {late.size} faulty windows{between})"
        )
    elif split:
        note = _growth(early, d, rec) + (
            f" (the first {split} and the next {idx.size - split} faulty windows diagnosed "
            "apart: no one fault of one size or one ramp explains them together"
            + (f"; {more} more not diagnosed)" if more else ")")
        )
    elif more:
        note = f" (from the first {idx.size} faulty windows; {more} more not diagnosed)"
    else:
        note = ""
    return DetectionDiagnosis(d, d.describe() + note, int(n))


def _split(pool: np.ndarray, apart: Any) -> tuple[int, Diagnosis, Diagnosis] | None:
    """An "unknown fault" that may be one fault which changed on the way (grew, then
    stayed): the flagged windows cut at a quarter, half and three quarters, the two
    parts diagnosed apart and joined (``apart``); the cut whose joined best hypothesis
    scores best and is not "unknown", as (windows before the cut, early diagnosis,
    joined), or None."""
    best: tuple[int, Diagnosis, Diagnosis] | None = None
    for m in sorted({round(f * pool.size) for f in (0.25, 0.5, 0.75)} - {0, pool.size}):
        both = apart(pool[:m], pool[m:])
        if both is None:
            continue
        early, j = both
        if not j.unknown and (best is None or j.best.score < best[2].best.score):
            best = (m, early, j)
    return best


def _growth(early: Diagnosis, joined: Diagnosis, rec: Dataset) -> str:
    """How a fault that is steady now grew at first, in words (empty when the first
    faulty windows show no ramp of the diagnosed kind, or it still ramps now)."""
    best = joined.best
    if (
        joined.unknown
        or best.mode == "ramp"
        or best.fault not in {h.fault for h in early.hypotheses}
    ):
        return ""
    first = early.hypothesis(best.fault)
    if first.mode != "ramp" or first.rate is None:
        return ""
    k = first.onset if first.onset is not None else early.segments[0][0]
    return (
        f"; it grew at about {first.rate:+.3g} {first.rate_unit} from {k * float(rec.dt):.0f} s "
        "into the record (its first faulty windows) and is steady in the last ones"
    )


def _touching(e: Any, a: int, b: int) -> bool:
    """Whether window ``b`` starts where window ``a`` ends or before (one run)."""
    return bool(e.start[b] <= e.end[a])
