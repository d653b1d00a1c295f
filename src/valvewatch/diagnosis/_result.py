"""The result of a diagnosis: each fitted hypothesis, and the ranked list with its text.

How the hypotheses are fitted and ranked, and when a diagnosis is "unknown fault", is
described in :mod:`valvewatch.diagnosis._diagnose`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ._identify import PhysicalFit

__all__ = ["GROUP_ODDS", "Diagnosis", "Hypothesis"]

Array = NDArray[np.float64]
#: A hypothesis is indistinguishable from the best when its probability is at least
#: the best's divided by this.
GROUP_ODDS = 20.0


@dataclass(frozen=True, eq=False)
class Hypothesis:
    """One fitted fault hypothesis.

    Attributes
    ----------
    fault : str
        Hypothesis kind (``'friction'``, ``'pressure_offset'``, ..., ``'healthy'``).
    size : float or None
        Estimated size in ``unit`` (None for the healthy model).
    unit : str or None
        Unit of ``size``.
    interval : (float, float) or None
        95 % interval of ``size``.
    baseline : float or None
        The healthy valve's value in ``unit`` (the friction before the fault, ...).
    score : float
        BIC (lower is better).
    probability : float
        BIC weight among the hypotheses of the diagnosis.
    residual_rms : float
        Root-mean-square residual of the fitted hypothesis, fraction of stroke.
    value : float
        The fitted parameter in its internal scale (NaN for the healthy model).
    sentence : str
        The hypothesis in words.
    prediction : ndarray of shape (n_samples,)
        The fitted model's measured position over the diagnosed samples (segments
        concatenated).
    onset : int or None
        Sample at which the fitted fault starts (in the record given; with
        ``onset=False``, None: the fault acts throughout). For a ramp: where it starts.
    mode : str
        ``'constant'`` (a fault of one size) or ``'ramp'`` (a size changing linearly in
        time; ``size`` is then the size at the last diagnosed sample), whichever the BIC
        prefers for this kind (see "Ramps" in :mod:`valvewatch.diagnosis._diagnose`).
    rate : float or None
        A ramp's rate of change, ``rate_unit`` (None for a constant fault).
    rate_interval : (float, float) or None
        95 % interval of ``rate``.
    rate_unit : str or None
        Unit of ``rate``: the size's unit per hour (``'% of stroke/h'``, ``'kPa/h'``).
    """

    fault: str
    size: float | None
    unit: str | None
    interval: tuple[float, float] | None
    baseline: float | None
    score: float
    probability: float
    residual_rms: float
    value: float
    sentence: str
    prediction: Array = field(repr=False)
    onset: int | None = None
    mode: str = "constant"
    rate: float | None = None
    rate_interval: tuple[float, float] | None = None
    rate_unit: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """``{"fault", "score", "probability", "size", "unit", "interval", "baseline",
        "onset", "mode", "rate", "rate_unit", "rate_interval"}``."""
        return {
            "fault": self.fault,
            "score": self.score,
            "probability": self.probability,
            "size": self.size,
            "unit": self.unit,
            "interval": None if self.interval is None else list(self.interval),
            "baseline": self.baseline,
            "onset": self.onset,
            "mode": self.mode,
            "rate": self.rate,
            "rate_unit": self.rate_unit,
            "rate_interval": None if self.rate_interval is None else list(self.rate_interval),
        }


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Every hypothesis fitted to a faulty stretch, best first.

    Attributes
    ----------
    hypotheses : tuple of Hypothesis
        Ranked by BIC, best first.
    healthy : PhysicalFit
        The healthy valve the hypotheses start from.
    unknown : bool
        True when even the best hypothesis leaves a residual much larger than the
        healthy level (see "Unknown fault" in
        :mod:`valvewatch.diagnosis._diagnose`).
    residual_ratio : float
        ``(RSS_best / n) / rms_healthy^2``.
    ratio_bound : float
        The bound that ``residual_ratio`` is compared against.
    n_samples : int
        Samples diagnosed.
    n_effective : float
        Effective sample size used in the BIC.
    segments : tuple of (start, stop)
        Sample ranges diagnosed (in the record given to :func:`diagnose_record`; one
        ``(0, n)`` for :func:`diagnose`).
    """

    hypotheses: tuple[Hypothesis, ...]
    healthy: PhysicalFit
    unknown: bool
    residual_ratio: float
    ratio_bound: float
    n_samples: int
    n_effective: float
    segments: tuple[tuple[int, int], ...]

    @property
    def best(self) -> Hypothesis:
        """The best-ranked hypothesis (even when the diagnosis is "unknown fault")."""
        return self.hypotheses[0]

    @property
    def group(self) -> tuple[str, ...]:
        """Kinds the record cannot tell from the best: probability >= 1/20 of the best's."""
        p0 = self.best.probability
        return tuple(h.fault for h in self.hypotheses if h.probability * GROUP_ODDS >= p0)

    def hypothesis(self, fault: str) -> Hypothesis:
        """The fitted hypothesis of one kind."""
        for h in self.hypotheses:
            if h.fault == fault:
                return h
        raise ParameterError(
            f"The 'fault' parameter must be one of {[h.fault for h in self.hypotheses]}. "
            f"Got {fault!r} instead."
        )

    def to_dict(self) -> list[dict[str, Any]]:
        """The ranked list of the ``detect`` summary's ``diagnosis``.

        When the diagnosis is "unknown fault", an entry ``{"fault": "unknown", ...}``
        with the residual ratio and its bound comes first, then the hypotheses.
        """
        out = [h.to_dict() for h in self.hypotheses]
        if self.unknown:
            out.insert(
                0,
                {
                    "fault": "unknown",
                    "score": None,
                    "probability": None,
                    "size": self.residual_ratio,
                    "unit": "residual energy / healthy",
                    "interval": [self.ratio_bound, None],
                    "baseline": 1.0,
                    "onset": None,
                    "mode": None,
                    "rate": None,
                    "rate_unit": None,
                    "rate_interval": None,
                },
            )
        return out

    def summary(self) -> dict[str, Any]:
        """Everything in a JSON-able dict: the ranked list and the test of "unknown"."""
        return {
            "diagnosis": self.to_dict(),
            "unknown": self.unknown,
            "group": list(self.group),
            "residual_ratio": self.residual_ratio,
            "ratio_bound": self.ratio_bound,
            "samples": self.n_samples,
            "effective_samples": self.n_effective,
            "segments": [list(s) for s in self.segments],
            "healthy": self.healthy.to_dict(),
            "description": self.describe(),
        }

    def describe(self) -> str:
        """The diagnosis in words, e.g. ``'friction rose from 4.9 % to about 9.7 % ...'``."""
        b = self.best
        if self.unknown:
            return (
                f"unknown fault: even the best hypothesis ({b.sentence}) leaves a residual "
                f"{self.residual_ratio:.2g} times the healthy level (bound "
                f"{self.ratio_bound:.2g})"
            )
        text = f"{b.sentence} (probability {b.probability:.2f})"
        others = [self.hypothesis(k) for k in self.group if k != b.fault]
        if others and b.fault != "healthy":
            alt = "; ".join(h.sentence for h in others)
            text += f"; the record cannot tell this from: {alt}"
        return text
