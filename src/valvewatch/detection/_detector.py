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
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ._base import DecisionRule, check_rule_fits, rule_from_dict
from ._energies import (
    DEFAULT_WINDOW,
    WindowEnergies,
    record_energies,
    window_bounds,
    window_energies,
)
from ._predictor import Predictor, residual, residual_blocks
from ._time_axis import TimeAxis

__all__ = [
    "RESTARTS",
    "DetectionResult",
    "NonFiniteEnergyError",
    "detect",
    "residual_rms_pct",
    "rule_from_dict",
    "windowed_energies",
]

RESTARTS: tuple[str, ...] = ("segment", "window")


class NonFiniteEnergyError(ParameterError):
    """The predictor gave NaN or infinite energies: no window can be judged.

    Attributes
    ----------
    window : (int, int)
        Start and end (sample indices) of the first such window.
    count : int
        Windows affected.
    """

    def __init__(self, message: str, window: tuple[int, int], count: int) -> None:
        super().__init__(message)
        self.window = window
        self.count = count


def residual_rms_pct(energy_residual: ArrayLike, samples: ArrayLike) -> NDArray[np.float64]:
    """The rms residual of windows in % of stroke: ``100 * sqrt(E_r / n)``.

    The one definition of a window's ``residual_rms_pct`` (``detect``, the fleet's window
    tables and the monitor). ``energy_residual`` is each window's residual energy (sum of
    squared residuals, fraction of stroke squared), ``samples`` its length.
    """
    e = np.asarray(energy_residual, dtype=np.float64)
    n = np.maximum(np.asarray(samples), 1)
    with np.errstate(invalid="ignore"):
        return 100.0 * np.sqrt(e / n)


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
        The rule's verdict on each window (``rule.predict``; by default
        ``score > threshold``).
    threshold : float
        The rule's threshold on the score.
    rule : dict
        Description of the rule (``DecisionRule.to_dict()``).
    prediction : ndarray of shape (n_samples,)
        Free-run prediction (NaN in samples outside every scored segment); with
        ``restart="window"`` and overlapping windows, the prediction of the latest window.
        Empty when the detection kept per-window results only (``keep_signals=False``).
    residual : ndarray of shape (n_samples,)
        ``y - prediction`` (NaN where there is no prediction); empty with ``prediction``.
    window, step : int
        Window length and step, samples.
    restart : str
        Where the predictor was started from measured outputs: 'segment' or 'window'.
    segments : tuple of (start, stop)
        The contiguous segments processed.
    time : TimeAxis, optional
        The record's time axis (:meth:`with_time`). With it, :meth:`windows` and
        :meth:`summary` count sample indices in the whole record (the samples a gap left
        out included) and give each window its wall-clock ``start_time`` and
        ``end_time``; ``energies.start``/``end`` stay indices into the arrays above.
    record_samples : int, optional
        The record's length when ``prediction`` is not kept (see :attr:`n_samples`).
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
    time: TimeAxis | None = None
    record_samples: int | None = None

    @property
    def n_windows(self) -> int:
        return len(self.energies)

    @property
    def n_samples(self) -> int:
        """Samples of the record (``prediction``'s length when it is kept)."""
        return self.prediction.size if self.record_samples is None else self.record_samples

    def with_time(self, time: TimeAxis) -> DetectionResult:
        """The same result carrying the record's time axis (one time per sample)."""
        if not isinstance(time, TimeAxis) or time.n_samples != self.n_samples:
            got = time.n_samples if isinstance(time, TimeAxis) else type(time).__name__
            raise ParameterError(
                f"The 'time' parameter must be a TimeAxis of {self.n_samples} samples "
                f"(one per sample of the record). Got {got}."
            )
        return replace(self, time=time)

    @property
    def residual_rms(self) -> NDArray[np.float64]:
        """Rms residual of each window, in the unit of the normalised output (fraction of
        stroke): ``sqrt(E_r / window length)``; :func:`residual_rms_pct` is 100 times it."""
        e = self.energies
        n = np.maximum(e.end - e.start, 1)
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.asarray(e.residual, dtype=np.float64) / n)

    def _index(self, k: int) -> int:
        return int(self.time.index(k)) if self.time is not None else int(k)

    def summary(self) -> dict[str, Any]:
        """Counts and settings as a JSON-able dict."""
        n = self.n_windows
        k = int(self.faulty.sum())
        first_k = int(self.energies.start[np.argmax(self.faulty)]) if k else None
        first = None if first_k is None else self._index(first_k)
        n_samples = self.n_samples
        scored = np.zeros(n_samples, dtype=bool)
        for a, b in zip(self.energies.start, self.energies.end, strict=True):
            scored[a:b] = True
        short = [list(s) for s in self.segments if s[1] - s[0] < self.window]
        out: dict[str, Any] = {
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
        if self.time is not None:
            out["first_faulty_time"] = (
                None if first_k is None else self.time.stamp(self.time.time_s[first_k])
            )
        return out

    def windows(self) -> list[dict[str, Any]]:
        """One dict per window, with the keys of the ``detect --json`` contract.

        ``start``/``end`` are sample indices (end exclusive) counted in the whole record
        when the result has a time axis; ``start_time``/``end_time`` (only then) are ISO
        8601 text when the record had date-times, else seconds; ``residual_rms_pct`` is
        the rms residual in % of the output's range (of stroke for a position).
        """
        e = self.energies
        rms = self.residual_rms
        out = []
        for i in range(len(e)):
            a, b = int(e.start[i]), int(e.end[i])
            start = self._index(a)
            w: dict[str, Any] = {"start": start, "end": start + (b - a)}
            if self.time is not None:
                w["start_time"], w["end_time"] = self.time.window_times(a, b)
            w.update(
                {
                    "energy_input": float(e.input[i]),
                    "energy_output": float(e.output[i]),
                    "energy_residual": float(e.residual[i]),
                    "residual_rms_pct": float(100.0 * rms[i]),
                    "score": float(self.score[i]),
                    "faulty": bool(self.faulty[i]),
                }
            )
            out.append(w)
        return out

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


#: Samples of a segment predicted at a time (rounded down to whole window steps): the
#: free run carries its state from one block to the next, and only a block's residual
#: (and the windows that reach into the next block) is held.
DEFAULT_BLOCK = 1 << 18


def _block_stops(n: int, window: int, step: int, block: int) -> list[int]:
    """Where the blocks of an ``n``-sample segment end: every whole number of steps of
    about ``block`` samples (at least a window), the last at ``n``."""
    size = max(window, (int(block) // step) * step)
    return [*range(size, n, size), n]


def _segment_energies(
    predictor: Predictor,
    u: NDArray[np.float64],
    y: NDArray[np.float64],
    extra: NDArray[np.float64] | None,
    window: int,
    step: int,
    block: int,
    keep: NDArray[np.float64] | None,
) -> WindowEnergies:
    """The windows of one segment, the free run block by block (its prediction into
    ``keep`` when given): each window's energies from the same samples as one run's."""
    bounds = window_bounds(u.size, window, step)
    parts: list[WindowEnergies] = []
    r_held, held_from, j, a = np.zeros(0), 0, 0, 0  # residual of samples held_from:a
    stops = _block_stops(u.size, window, step, block)
    for b, (r, yh) in zip(stops, residual_blocks(predictor, u, y, extra, stops), strict=True):
        if keep is not None:
            keep[a:b] = yh
        r_held = r if r_held.size == 0 else np.concatenate([r_held, r])
        k = j + int(np.searchsorted(bounds[j:, 1], b, side="right"))
        if k > j:
            lo = int(bounds[j, 0])
            got = window_energies(u[lo:b], y[lo:b], r_held[lo - held_from :], window, step)
            parts.append(got.shifted(lo))
            j = k
        nxt = int(bounds[j, 0]) if j < len(bounds) else b
        r_held, held_from, a = r_held[nxt - held_from :], nxt, b
    return WindowEnergies.concatenate(parts)


def windowed_energies(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    *,
    window: int = DEFAULT_WINDOW,
    step: int | None = None,
    segments: Sequence[tuple[int, int]] | None = None,
    restart: str = "segment",
    extra: ArrayLike | None = None,
    block: int = DEFAULT_BLOCK,
    keep_prediction: bool = True,
) -> tuple[WindowEnergies, NDArray[np.float64]]:
    """Energies of every window of a record and the free-run prediction.

    See :func:`detect` for the arguments. Returns ``(energies, prediction)``; the
    prediction is NaN outside the processed segments, and empty without
    ``keep_prediction``.
    """
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim != 1 or ya.shape != ua.shape:
        raise ParameterError(
            f"The 'u' and 'y' arguments must be 1-D of one length. Got {ua.shape} and {ya.shape}."
        )
    ea = None if extra is None else np.asarray(extra, dtype=np.float64)
    if ea is not None and (ea.ndim != 2 or ea.shape[0] != ua.size):
        raise ParameterError(
            f"The 'extra' argument must have shape ({ua.size}, n_extra). Got {ea.shape}."
        )
    if restart not in RESTARTS:
        raise ParameterError(
            f"The 'restart' parameter must be one of {RESTARTS}. Got {restart!r} instead."
        )
    window_bounds(0, window, step)  # validates window and step
    step_ = int(window) if step is None else int(step)
    segs = _check_segments(segments, ua.size)
    yhat = np.full(ua.size if keep_prediction else 0, np.nan)
    parts: list[WindowEnergies] = []
    for a, b in segs:
        if b - a < window:
            continue
        us, ys = ua[a:b], ya[a:b]
        es = None if ea is None else ea[a:b]
        if restart == "segment":
            keep = yhat[a:b] if keep_prediction else None
            e = _segment_energies(predictor, us, ys, es, int(window), step_, block, keep)
            parts.append(e.shifted(a))
        else:
            bounds = window_bounds(b - a, window, step_)
            starts = bounds[:, 0]
            uw = sliding_window_view(us, window)[starts]
            yw = sliding_window_view(ys, window)[starts]
            ew = None if es is None else sliding_window_view(es, window, axis=0)[starts]
            r, yh = residual(predictor, uw, yw, None if ew is None else ew.transpose(0, 2, 1))
            for j, s in enumerate(starts if keep_prediction else ()):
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
    time: TimeAxis | None = None,
    extra: ArrayLike | None = None,
    keep_signals: bool = True,
    block: int = DEFAULT_BLOCK,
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
        A fitted rule (:class:`SigmoidClassifier`, :class:`CommonThreshold`,
        :class:`OneClassThreshold` or any other registered rule). Its ``score`` and
        ``predict`` give each window's score and verdict. A rule calibrated on a record
        (:func:`calibrate_one_class_rule`) remembers its window length and its predictor,
        and is refused for another.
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
    time : TimeAxis, optional
        The record's time axis, carried by the result (see :meth:`DetectionResult.with_time`).
    extra : array_like of shape (n_samples, n_extra), optional
        The extra measured inputs of a multi-input predictor (normalised as it was
        trained), aligned with ``u``; required for such a predictor.
    keep_signals : bool
        Keep the prediction and the residual of every sample in the result (default);
        False keeps the per-window results only (a long record's, when nothing is drawn).
    block : int
        Samples of a segment predicted at a time (rounded down to whole steps, at least a
        window; with ``restart="segment"``): the free run carries its state from block to
        block, so the windows are those of one run, bit for bit.

    Returns
    -------
    DetectionResult

    Raises
    ------
    ParameterError
        If ``rule`` was calibrated on windows of another length than ``window`` or for
        another predictor.
    NonFiniteEnergyError
        If the predictor gives NaN or infinite energies in any window (a damaged model):
        such a window must not be judged normal.
    """
    window_bounds(0, window, step)  # validates window and step
    check_rule_fits(rule, predictor, window)
    energies, yhat = windowed_energies(
        predictor, u, y, window=window, step=step, segments=segments, restart=restart,
        extra=extra, block=block, keep_prediction=keep_signals,
    )  # fmt: skip
    finite = np.isfinite(energies.input) & np.isfinite(energies.output)
    finite &= np.isfinite(energies.residual)
    if not finite.all():
        k = int(np.flatnonzero(~finite)[0])
        a, b = int(energies.start[k]), int(energies.end[k])
        raise NonFiniteEnergyError(
            f"The predictor gives non-finite energies in {int((~finite).sum())} of "
            f"{finite.size} windows (the first at samples {a}..{b}); no verdict is given",
            (a, b),
            int((~finite).sum()),
        )
    if len(energies):
        score = np.asarray(rule.score(energies), dtype=np.float64)
        faulty = np.asarray(rule.predict(energies), dtype=bool)
    else:
        score, faulty = np.zeros(0), np.zeros(0, dtype=bool)
    thr = float(rule.threshold_)
    ya = np.asarray(y, dtype=np.float64)
    result = DetectionResult(
        energies=energies,
        score=score,
        faulty=faulty,
        threshold=thr,
        rule=rule.to_dict(),
        prediction=yhat,
        residual=ya - yhat if keep_signals else np.zeros(0),
        window=int(window),
        step=int(window) if step is None else int(step),
        restart=restart,
        segments=_check_segments(segments, ya.size),
        record_samples=None if keep_signals else int(ya.size),
    )
    return result if time is None else result.with_time(time)
