"""The fault hypotheses of the paper's valve: one table, one fitted parameter each.

Every hypothesis changes exactly one thing of the healthy valve identified by
:func:`~valvewatch.diagnosis.identify_valve` (its :class:`PhysicalFit`) and keeps the
rest:

============== ============================== ====================================
kind           parameter fitted               size reported (unit)
============== ============================== ====================================
healthy        none                           (no size)
friction       new Coulomb friction F         new F (% of stroke)
pressure_offset extra input offset            the offset (kPa)
stroke_time    new stroke time Ts (in ln)     new Ts (s)
time_constant  new time constant Tc (in ln)   new Tc (s)
sensor_bias    position-sensor bias b         b (% of stroke)
sensor_gain    position-sensor gain g         g (ratio)
============== ============================== ====================================

A new hypothesis is one more :class:`HypothesisKind` in :data:`HYPOTHESES`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ._forward import Candidate
from ._identify import PhysicalFit

__all__ = [
    "HYPOTHESES",
    "HypothesisKind",
    "hypothesis_kind",
    "hypothesis_kinds",
    "hypothesis_unit",
    "offset_words",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class HypothesisKind:
    """One candidate fault: how its parameter changes the healthy valve, and its words.

    Attributes
    ----------
    kind : str
        Name used in results and JSON (``'friction'``, ``'pressure_offset'``, ...).
    label : str
        Words for the fault in a sentence.
    unit : str or None
        Unit of the reported size.
    n_params : int
        Parameters fitted (0 for the healthy model, else 1).
    bounds : callable (PhysicalFit) -> (low, high)
        Bounds of the fitted parameter ``x``.
    grid : callable (PhysicalFit) -> ndarray
        Coarse grid of ``x`` searched before the local refinement.
    candidate : callable (PhysicalFit, x) -> Candidate
        The valve and transmitter that ``x`` stands for.
    size : callable (PhysicalFit, x) -> float
        The reported size for ``x`` (in ``unit``); monotonic increasing in ``x``.
    baseline : callable (PhysicalFit) -> float or None
        The healthy value in the same unit (None where the fault has no healthy value).
    sentence : callable (PhysicalFit, size) -> str
        The hypothesis in words.
    """

    kind: str
    label: str
    unit: str | None
    n_params: int
    bounds: Callable[[PhysicalFit], tuple[float, float]]
    grid: Callable[[PhysicalFit], Array]
    candidate: Callable[[PhysicalFit, float], Candidate]
    size: Callable[[PhysicalFit, float], float]
    baseline: Callable[[PhysicalFit], float | None]
    sentence: Callable[[PhysicalFit, float], str]


def offset_words(h: PhysicalFit) -> str:
    """What an input offset is, in the healthy fit's input unit."""
    if h.input_unit == "kPa":
        return "input pressure offset"
    return "input offset"


def _offset_sentence(h: PhysicalFit, s: float) -> str:
    return (
        f"{offset_words(h)} of about {s:+.1f} {h.input_unit} (I/P converter calibration, "
        "spring or air line)"
    )


def _rose(what: str, old: float, new: float, unit: str, fmt: str = ".1f") -> str:
    verb = "rose" if new >= old else "fell"
    return f"{what} {verb} from {old:{fmt}} {unit} to about {new:{fmt}} {unit}"


def _none_bounds(h: PhysicalFit) -> tuple[float, float]:
    return (0.0, 0.0)


def _log_grid(v: float) -> Array:
    return np.log(v) + np.linspace(math.log(0.25), math.log(6.0), 29)


HYPOTHESES: tuple[HypothesisKind, ...] = (
    HypothesisKind(
        kind="healthy",
        label="no fault",
        unit=None,
        n_params=0,
        bounds=_none_bounds,
        grid=lambda h: np.zeros(1),
        candidate=lambda h, x: h.candidate(),
        size=lambda h, x: math.nan,
        baseline=lambda h: None,
        sentence=lambda h, s: "no fault: the healthy valve explains the record",
    ),
    HypothesisKind(
        kind="friction",
        label="friction change",
        unit="% of stroke",
        n_params=1,
        bounds=lambda h: (0.0, 0.5),
        grid=lambda h: np.linspace(0.0, 0.45, 46),
        candidate=lambda h, x: replace(h.candidate(), params=replace(h.params, friction=x)),
        size=lambda h, x: 100.0 * x,
        baseline=lambda h: 100.0 * h.friction,
        sentence=lambda h, s: _rose("friction", 100 * h.friction, s, "%") + " of stroke",
    ),
    HypothesisKind(
        kind="pressure_offset",
        label="input pressure offset",
        unit="kPa",
        n_params=1,
        bounds=lambda h: (-0.5, 0.5),
        grid=lambda h: np.linspace(-0.4, 0.4, 81),
        candidate=lambda h, x: replace(h.candidate(), offset=h.offset + x),
        size=lambda h, x: x * h.input_span_kpa,
        baseline=lambda h: 0.0,
        sentence=_offset_sentence,
    ),
    HypothesisKind(
        kind="stroke_time",
        label="stroke-time change",
        unit="s",
        n_params=1,
        bounds=lambda h: (math.log(0.02), math.log(200.0)),
        grid=lambda h: _log_grid(h.stroke_time_s),
        candidate=lambda h, x: replace(
            h.candidate(), params=replace(h.params, stroke_time_s=math.exp(x))
        ),
        size=lambda h, x: math.exp(x),
        baseline=lambda h: h.stroke_time_s,
        sentence=lambda h, s: (
            _rose("stroke time", h.stroke_time_s, s, "s", ".2g")
            + " (air supply pressure or air line)"
        ),
    ),
    HypothesisKind(
        kind="time_constant",
        label="time-constant change",
        unit="s",
        n_params=1,
        bounds=lambda h: (math.log(0.005), math.log(100.0)),
        grid=lambda h: _log_grid(h.time_constant_s),
        candidate=lambda h, x: replace(
            h.candidate(), params=replace(h.params, time_constant_s=math.exp(x))
        ),
        size=lambda h, x: math.exp(x),
        baseline=lambda h: h.time_constant_s,
        sentence=lambda h, s: _rose("time constant", h.time_constant_s, s, "s", ".2g"),
    ),
    HypothesisKind(
        kind="sensor_bias",
        label="position-sensor bias",
        unit="% of stroke",
        n_params=1,
        bounds=lambda h: (-0.5, 0.5),
        grid=lambda h: np.linspace(-0.3, 0.3, 61),
        candidate=lambda h, x: replace(h.candidate(), bias=x),
        size=lambda h, x: 100.0 * x,
        baseline=lambda h: 0.0,
        sentence=lambda h, s: (
            f"position sensor reads about {abs(s):.1f} % of stroke "
            f"{'high' if s >= 0 else 'low'} (transmitter bias)"
        ),
    ),
    HypothesisKind(
        kind="sensor_gain",
        label="position-sensor gain",
        unit="ratio",
        n_params=1,
        bounds=lambda h: (0.5, 2.0),
        grid=lambda h: np.linspace(0.7, 1.4, 36),
        candidate=lambda h, x: replace(h.candidate(), gain=x),
        size=lambda h, x: x,
        baseline=lambda h: 1.0,
        sentence=lambda h, s: (
            f"position sensor gain of about {s:.3f} (reads {100 * abs(s - 1):.1f} % "
            f"{'more' if s >= 1 else 'less'} travel than the stem makes)"
        ),
    ),
)

_BY_KIND = {h.kind: h for h in HYPOTHESES}


def hypothesis_unit(kind: HypothesisKind, healthy: PhysicalFit) -> str | None:
    """The unit of a hypothesis's size for this healthy valve (an offset's: its input unit)."""
    return healthy.input_unit if kind.unit == "kPa" else kind.unit


def hypothesis_kinds() -> tuple[str, ...]:
    """Names of every hypothesis, the healthy model first."""
    return tuple(_BY_KIND)


def hypothesis_kind(kind: str) -> HypothesisKind:
    """The table entry of one hypothesis kind."""
    if kind not in _BY_KIND:
        raise ParameterError(
            f"The 'kind' parameter must be one of {hypothesis_kinds()}. Got {kind!r} instead."
        )
    return _BY_KIND[kind]
