"""The paper's Fig. 2: predictor beside the valve, window energies, decision rule.

:func:`detect` runs a predictor of the healthy valve in parallel with a record, forms
the residual, the energies of every window and the verdict of a decision rule.

* Each contiguous segment of the record (see ``segments``) is processed on its own: the
  predictor is started from the measured output at the start of the segment and runs
  free to its end (``restart="segment"``, the default), and windows never straddle a gap.
* With ``restart="window"`` the predictor is restarted from the measured output at the
  start of every window instead, so every window looks like one of the paper's trials
  (a 160-sample record started from the measured position), whatever came before it.
* Windows are consecutive by default (``step = window``) or sliding (``step < window``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError
from ._base import DecisionRule
from ._classifier import SigmoidClassifier
from ._energies import (
    DEFAULT_WINDOW,
    WindowEnergies,
    record_energies,
    window_bounds,
    window_energies,
)
from ._predictor import Predictor, residual
from ._thresholds import CommonThreshold, OneClassThreshold
from ._tolerance import ToleranceThreshold

__all__ = ["RESTARTS", "DetectionResult", "detect", "rule_from_dict", "windowed_energies"]

RESTARTS: tuple[str, ...] = ("segment", "window")

_RULES: dict[str, type[DecisionRule]] = {
    "classifier": SigmoidClassifier,
    "threshold": CommonThreshold,
    "one-class": OneClassThreshold,
    "tolerance": ToleranceThreshold,
}


def rule_from_dict(d: dict[str, Any]) -> DecisionRule:
    """Rebuild a fitted decision rule from its ``to_dict()`` description."""
    if not isinstance(d, dict) or d.get("rule") not in _RULES:
        got = d.get("rule") if isinstance(d, dict) else type(d).__name__
        raise ModelFileError(f"unknown decision rule {got!r}; expected one of {', '.join(_RULES)}")
    return _RULES[d["rule"]].from_dict(d)  # type: ignore[attr-defined]


@dataclass(frozen=True, eq=False)
class DetectionResult:
    """Verdicts of a decision rule on the windows of one record.

    Attributes
    ----------
    energies : WindowEnergies
        Energies of every window; ``start``/``end`` are sample indices in the record.
    score : ndarray of shape (n_windows,)
        The rule's score of each window.
    faulty : ndarray of bool, shape (n_windows,)
        ``score > threshold``.
    threshold : float
        The rule's threshold on the score.
    rule : dict
        Description of the rule (``DecisionRule.to_dict()``).
    prediction : ndarray of shape (n_samples,)
        Free-run prediction (NaN in samples outside every scored segment); with
        ``restart="window"`` and overlapping windows, the prediction of the latest window.
    residual : ndarray of shape (n_samples,)
        ``y - prediction`` (NaN where there is no prediction).
    window, step : int
        Window length and step, samples.
    restart : str
        Where the predictor was started from measured outputs: 'segment' or 'window'.
    segments : tuple of (start, stop)
        The contiguous segments processed.
    """

    energies: WindowEnergies
    score: NDArray[np.float64]
    faulty: NDArray[np.bool_]
    threshold: float
    rule: dict[str, Any]
    prediction: NDArray[np.float64]
    residual: NDArray[np.float64]
    window: int
    step: int
    restart: str
    segments: tuple[tuple[int, int], ...]

    @property
    def n_windows(self) -> int:
        return len(self.energies)

    def summary(self) -> dict[str, Any]:
        """Counts and settings as a JSON-able dict."""
        n = self.n_windows
        k = int(self.faulty.sum())
        first = int(self.energies.start[np.argmax(self.faulty)]) if k else None
        n_samples = int(self.prediction.size)
        scored = np.zeros(n_samples, dtype=bool)
        for a, b in zip(self.energies.start, self.energies.end, strict=True):
            scored[a:b] = True
        short = [list(s) for s in self.segments if s[1] - s[0] < self.window]
        return {
            "windows": n,
            "faulty": k,
            "faulty_fraction": k / n if n else None,
            "first_faulty_start": first,
            "rule": self.rule.get("rule"),
            "threshold": self.threshold,
            "window": self.window,
            "step": self.step,
            "restart": self.restart,
            "samples": n_samples,
            "samples_scored": int(scored.sum()),
            "segments": len(self.segments),
            "segments_too_short": short,
        }

    def windows(self) -> list[dict[str, Any]]:
        """One dict per window, with the keys of the ``detect --json`` contract."""
        e = self.energies
        return [
            {
                "start": int(e.start[i]),
                "end": int(e.end[i]),
                "energy_input": float(e.input[i]),
                "energy_output": float(e.output[i]),
                "energy_residual": float(e.residual[i]),
                "score": float(self.score[i]),
                "faulty": bool(self.faulty[i]),
            }
            for i in range(len(e))
        ]

    def to_dict(self) -> dict[str, Any]:
        """``{"windows": [...], "summary": {...}}`` as in the ``detect --json`` contract."""
        return {"windows": self.windows(), "summary": self.summary()}


def _check_segments(
    segments: Sequence[tuple[int, int]] | None, n: int
) -> tuple[tuple[int, int], ...]:
    if segments is None:
        return ((0, n),)
    segs = tuple((int(a), int(b)) for a, b in segments)
    last = 0
    for a, b in segs:
        if not (last <= a < b <= n):
            raise ParameterError(
                f"The 'segments' must be increasing, non-overlapping ranges inside 0..{n}. "
                f"Got ({a}, {b})."
            )
        last = b
    return segs


def windowed_energies(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    *,
    window: int = DEFAULT_WINDOW,
    step: int | None = None,
    segments: Sequence[tuple[int, int]] | None = None,
    restart: str = "segment",
) -> tuple[WindowEnergies, NDArray[np.float64]]:
    """Energies of every window of a record and the free-run prediction.

    See :func:`detect` for the arguments. Returns ``(energies, prediction)``; the
    prediction is NaN outside the processed segments.
    """
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim != 1 or ya.shape != ua.shape:
        raise ParameterError(
            f"The 'u' and 'y' arguments must be 1-D of one length. Got {ua.shape} and {ya.shape}."
        )
    if restart not in RESTARTS:
        raise ParameterError(
            f"The 'restart' parameter must be one of {RESTARTS}. Got {restart!r} instead."
        )
    window_bounds(0, window, step)  # validates window and step
    step_ = int(window) if step is None else int(step)
    segs = _check_segments(segments, ua.size)
    yhat = np.full(ua.size, np.nan)
    parts: list[WindowEnergies] = []
    for a, b in segs:
        if b - a < window:
            continue
        us, ys = ua[a:b], ya[a:b]
        if restart == "segment":
            r, yh = residual(predictor, us, ys)
            yhat[a:b] = yh
            parts.append(window_energies(us, ys, r, window, step_).shifted(a))
        else:
            bounds = window_bounds(b - a, window, step_)
            starts = bounds[:, 0]
            uw = sliding_window_view(us, window)[starts]
            yw = sliding_window_view(ys, window)[starts]
            r, yh = residual(predictor, uw, yw)
            for j, s in enumerate(starts):
                yhat[a + s : a + s + window] = yh[j]
            e = record_energies(uw, yw, r)
            parts.append(
                WindowEnergies(
                    starts + a,
                    starts + a + window,
                    e.input,
                    e.output,
                    e.residual,
                    e.input_centred,
                    e.output_centred,
                )
            )
    return WindowEnergies.concatenate(parts), yhat


def detect(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    rule: DecisionRule,
    *,
    window: int = DEFAULT_WINDOW,
    step: int | None = None,
    segments: Sequence[tuple[int, int]] | None = None,
    restart: str = "segment",
) -> DetectionResult:
    """Run the fault detector of the paper's Fig. 2 on one record.

    Parameters
    ----------
    predictor : Predictor
        Model of the healthy valve (``predict(u, y_init=..., mode="free-run")``).
    u : array_like of shape (n_samples,)
        Valve input, normalised 0..1.
    y : array_like of shape (n_samples,)
        Measured stem position, fraction of stroke.
    rule : DecisionRule
        A fitted rule: :class:`SigmoidClassifier`, :class:`CommonThreshold` or
        :class:`OneClassThreshold`.
    window : int
        Samples per window (default 160).
    step : int, optional
        Samples between window starts (default ``window``: consecutive windows).
    segments : sequence of (start, stop), optional
        Contiguous stretches of the record (default: all of it); each is processed
        separately and windows never cross from one to the next.
    restart : {'segment', 'window'}
        Start the predictor from the measured output once per segment (default) or at
        every window.

    Returns
    -------
    DetectionResult
    """
    energies, yhat = windowed_energies(
        predictor, u, y, window=window, step=step, segments=segments, restart=restart
    )
    score = rule.score(energies) if len(energies) else np.zeros(0)
    thr = float(rule.threshold_)
    ya = np.asarray(y, dtype=np.float64)
    return DetectionResult(
        energies=energies,
        score=score,
        faulty=score > thr,
        threshold=thr,
        rule=rule.to_dict(),
        prediction=yhat,
        residual=ya - yhat,
        window=int(window),
        step=int(window) if step is None else int(step),
        restart=restart,
        segments=_check_segments(segments, ya.size),
    )
