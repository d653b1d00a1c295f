"""The monitor's diagnosis of a faulty window: which fault, and how big (no I/O).

When a window is judged faulty, :class:`~valvewatch.live.ValveMonitor` keeps its samples
and the window before it (the context in which the fault's onset is fitted, as
``valvewatch detect`` does with ``context=window``) as a :class:`DiagnosisJob`;
:func:`diagnose_job` fits every fault hypothesis of the valve's physical model to them,
from the healthy parameters stored in the model file (:mod:`valvewatch.diagnosis`), and
gives a :class:`WindowDiagnosis`: the top hypothesis, the diagnosis in words and the
ranked list (``Diagnosis.to_dict``) as JSON. The monitor's service runs the jobs in one
worker thread, a bounded number per flush, so the asyncio loop is never held up by them.

A model without the healthy physical fit (``train`` skipped it), a valve whose input
range differs from the one the fit was made with, or a fit that fails, gives a
:class:`WindowDiagnosis` with no fault and the reason in ``text``; never an error.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..._advice import advice, condition_words
from ..._errors import ParameterError

__all__ = [
    "COMING",
    "DiagnosisJob",
    "WindowDiagnosis",
    "diagnose_job",
    "healthy_fit",
    "not_diagnosed",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class DiagnosisJob:
    """A faulty window's samples (normalised), with ``context`` samples before it.

    ``u[context:context + window]`` and ``y[...]`` are the window itself.
    """

    u: NDArray[np.float64]
    y: NDArray[np.float64]
    context: int
    window: int
    dt: float


@dataclass(frozen=True)
class WindowDiagnosis:
    """The diagnosis of one window, or why there is none.

    Attributes
    ----------
    fault, size, unit : str, float, str or None
        The top hypothesis (``fault='unknown'`` with no size when none explains the
        residual); all None without a diagnosis.
    text : str
        The diagnosis in words (``Diagnosis.describe``), or why there is none.
    ranked : str
        The ranked hypotheses as JSON text (``Diagnosis.to_dict``); empty without one.
    condition, action : str
        The valve's condition in words and the recommended action
        (:mod:`valvewatch._advice`); empty without a diagnosis.
    """

    fault: str | None
    size: float | None
    unit: str | None
    text: str
    ranked: str = ""
    condition: str = ""
    action: str = ""

    @property
    def diagnosed(self) -> bool:
        return self.fault is not None


def not_diagnosed(reason: str) -> WindowDiagnosis:
    """A :class:`WindowDiagnosis` that says why there is none."""
    return WindowDiagnosis(None, None, None, reason)


#: What a faulty window queued for its diagnosis says until the diagnosis is made.
COMING = WindowDiagnosis(None, None, None, "diagnosis coming", condition="diagnosis coming")


def healthy_fit(model: Any) -> tuple[Any, str]:
    """The valve model's healthy :class:`~valvewatch.diagnosis.PhysicalFit`, or None and why
    (:func:`valvewatch.pipeline.healthy_fit`, as ``detect`` reads it)."""
    if model is None:
        return None, "diagnosis unavailable: the valve has no model"
    from ...pipeline import healthy_fit as read_fit  # scipy: only once a window is faulty

    return read_fit(model)


def _finite(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x


def diagnose_job(fit: Any, job: DiagnosisJob, input_range: tuple[float, float]) -> WindowDiagnosis:
    """Diagnose one faulty window from the healthy fit ``fit`` (see the module notes).

    ``input_range`` is the valve's input range (kPa), which must be the fit's.
    """
    lo, hi = input_range
    if not (np.isclose(lo, fit.input_low_kpa) and np.isclose(hi, fit.input_high_kpa)):
        return not_diagnosed(
            f"no diagnosis: the valve's input range is {lo:g}..{hi:g}, the healthy "
            f"physical fit's {fit.input_low_kpa:g}..{fit.input_high_kpa:g} kPa"
        )
    from ...diagnosis import diagnose_record  # scipy and numba: only for a faulty window

    a = job.context
    try:
        d = diagnose_record(job.u, job.y, job.dt, fit, [(a, a + job.window)], context=a)
    except ParameterError as exc:
        return not_diagnosed(f"no diagnosis: {exc}")
    if d is None:  # pragma: no cover - there is a window
        return not_diagnosed("no diagnosis: no window")
    ranked = json.dumps(_finite(d.to_dict()))
    if d.unknown:
        words = condition_words("unknown", None, None)
        return WindowDiagnosis(
            "unknown", None, None, d.describe(), ranked, words, advice("unknown")
        )
    b = d.best
    size = None if b.size is None or not math.isfinite(b.size) else float(b.size)
    words = condition_words(b.fault, size, b.unit, b.baseline)
    return WindowDiagnosis(b.fault, size, b.unit, d.describe(), ranked, words, advice(b.fault))


def run_job(
    model: Any, fit_cache: dict[str, Any], job: DiagnosisJob, input_range: tuple[float, float]
) -> WindowDiagnosis:
    """:func:`diagnose_job` with the healthy fit read once into ``fit_cache``; never raises
    (an unexpected failure is logged and reported as the reason)."""
    try:
        if "fit" not in fit_cache:
            fit_cache["fit"], fit_cache["why"] = healthy_fit(model)
        if fit_cache["fit"] is None:
            return not_diagnosed(str(fit_cache["why"]))
        return diagnose_job(fit_cache["fit"], job, input_range)
    except Exception as exc:  # a diagnosis failure never stops monitoring
        logger.warning("diagnosis failed: %r", exc)
        return not_diagnosed(f"diagnosis failed: {exc!r}")
