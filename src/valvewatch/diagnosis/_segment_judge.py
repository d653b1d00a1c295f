"""The healthy physical model's judgement of one segment, window by window, causally.

A :class:`SegmentJudge` takes a segment's samples as they come (:meth:`SegmentJudge.add`)
and judges each window once its last sample is in (:meth:`SegmentJudge.judge`). It is
what :meth:`PhysicalDetector.judge <valvewatch.diagnosis.PhysicalDetector.judge>` runs on
every segment of a record and what the live monitor runs on its stream, so that a window
gets the same verdict, energy and threshold from both, to the bit. Nothing in a window's
judgement depends on a sample after its end:

* **the physical model's state** is carried from window to window: the stem position of
  the healthy valve and of every fault and tolerance candidate at the last sample
  simulated (the model's only state; a run continued from it equals the whole run);
* **the start of the segment** is estimated from the segment's first window only: the
  first measured position, or, when the healthy valve rests over the first ``k > 1``
  samples, the mean of the measured positions over those samples, ``k`` counted within
  the first window (the whole-record fit, :func:`~valvewatch.diagnosis._forward.
  predict_segments`, counts them over the whole rest);
* **the signal problems** of a window (spikes and frozen stretches,
  :func:`~valvewatch.detection.find_signal_problems`) are found on the window and the
  samples before it within the segment, at most :data:`CONTEXT_WINDOWS` windows in all:
  their robust spread, repeat rate and frozen-run length come from that stretch, not from
  the whole record, and a spike is at least :data:`SPIKE_NOISE_SIGMAS` standard deviations
  of the training residual's noise (a training-time floor: a quiet stretch's own spread is
  small);
* **the verdict** is :func:`~valvewatch.detection.judge_windows` on the window's own
  samples (residual, signatures, tolerance signatures, envelope).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..detection import (
    OperatingEnvelope,
    RoutineWindows,
    SignalProblems,
    WindowNoise,
    find_signal_problems,
    judge_windows,
)
from ..valve import simulate
from ._forward import _first_move
from ._identify import PhysicalFit
from ._targets import FaultTarget, HealthyTolerance

__all__ = ["CONTEXT_WINDOWS", "SegmentJudge", "WindowJudgement", "WindowTable"]

Array = NDArray[np.float64]

#: Windows of samples (the judged one and those before it) its signal problems are found on.
CONTEXT_WINDOWS = 4
#: The least spike, fraction of stroke, and in standard deviations of the training
#: residual's noise: a short context of a quiet stretch has a small robust spread of its
#: own, and would take the noise's tails for spikes.
MIN_SPIKE = 0.005
SPIKE_NOISE_SIGMAS = 6.0


class PhysicalDetector(Protocol):
    """What a :class:`SegmentJudge` reads of its
    :class:`~valvewatch.diagnosis.PhysicalDetector` (named here, not imported: the
    detector's ``judge`` runs the judge)."""

    @property
    def fit(self) -> PhysicalFit: ...
    @property
    def noise(self) -> WindowNoise: ...
    @property
    def envelope(self) -> OperatingEnvelope: ...
    @property
    def targets(self) -> Sequence[FaultTarget]: ...
    @property
    def tolerance(self) -> HealthyTolerance: ...
    @property
    def window(self) -> int: ...
    @property
    def false_alarm_rate(self) -> float: ...
    @property
    def min_power(self) -> float: ...
    @property
    def max_masked(self) -> float: ...
    @property
    def input_advance(self) -> int: ...
    @property
    def threshold_scale(self) -> float: ...


@dataclass(frozen=True, eq=False)
class WindowJudgement:
    """One window's judgement: its verdict and numbers, its signal problems, its prediction.

    Attributes
    ----------
    windows : RoutineWindows
        The one window (bounds counted in the segment's samples).
    problems : SignalProblems
        The window's spikes and frozen samples (masks of the window's length) and the
        numbers of the stretch they were found on.
    prediction : ndarray of shape (window,)
        The healthy prediction over the window.
    """

    windows: RoutineWindows
    problems: SignalProblems
    prediction: Array

    @property
    def verdict(self) -> str:
        """The window's verdict (one of :data:`~valvewatch.detection.VERDICTS`)."""
        return self.windows.verdict[0]


class SegmentJudge:
    """One segment judged window by window as its samples come (module notes).

    Parameters
    ----------
    detector : PhysicalDetector
        The healthy valve, its noise model, envelope, targets and tolerance.
    lookahead : int
        Simulate up to this many samples beyond a window's end when they are in (a
        record's later windows: one simulation for many windows, not one each). The
        numbers are the same for any ``lookahead``: the simulation carries its state, and
        the input held after the last sample added moves nothing that is kept.
    out : ndarray of shape (segment samples,), optional
        Write the healthy prediction of every sample here as it is simulated (a record's
        prediction, without a list of pieces to join).
    """

    def __init__(
        self,
        detector: PhysicalDetector,
        *,
        lookahead: int = 0,
        out: Array | None = None,
    ) -> None:
        det = self.det = detector
        fit = det.fit
        tol = det.tolerance.candidates(fit)
        cands = [fit.candidate(), *(t.candidate(fit) for t in det.targets)]
        cands += [c for pair in tol.values() for c in pair]
        self._names = [t.name for t in det.targets]
        self._tol_names = list(tol)
        self._params = [c.params for c in cands]
        self._off = np.array([c.offset for c in cands])[:, None]
        self._bias = np.array([c.bias for c in cands])
        self._gain = np.array([c.gain for c in cands])
        self._context = CONTEXT_WINDOWS * det.window
        self._min_spike = max(MIN_SPIKE, SPIKE_NOISE_SIGMAS * math.sqrt(det.noise.variance))
        self._lookahead = max(0, int(lookahead))
        self._out = out
        self._u = np.zeros(0)
        self._y = np.zeros(0)
        self._pred = np.zeros((len(cands), 0))  # measured predictions from _base on
        self._base = 0  # segment index of _u[0] and _pred[:, 0]
        self._state: Array | None = None  # true stem positions at sample _n_pred - 1
        self._n_pred = 0  # samples predicted

    def add(self, u: Array, y: Array) -> None:
        """Append the segment's next samples (normalised input and measured position)."""
        self._u = np.concatenate((self._u, np.asarray(u, dtype=np.float64)))
        self._y = np.concatenate((self._y, np.asarray(y, dtype=np.float64)))

    def _inputs(self, a: int, b: int) -> Array:
        """Each step's input from sample ``a`` to ``b`` (as the detector aligns it), the
        candidates' offsets added; the last one, which moves the stem past ``b - 1``, is
        not used and holds the last input where the next is not in yet."""
        adv = self.det.input_advance
        lo, hi = a + adv - self._base, b + adv - self._base
        u = self._u[lo : min(hi, self._u.size)]
        if u.size < b - a:
            u = np.concatenate((u, np.full(b - a - u.size, self._u[-1])))
        return np.broadcast_to(u, (len(self._params), b - a)) + self._off

    def _start(self, n: int) -> Array:
        """The true stem positions over the first ``n`` samples, started as the module
        notes say (the rest counted within the first window)."""
        y = self._y[: min(n, self.det.window)]
        y0 = np.clip((y[0] - self._bias) / self._gain, 0.0, 1.0)
        dt = self.det.fit.dt
        ub = self._inputs(0, y.size)
        k = _first_move(simulate(ub, self._params, dt=dt, y0=y0))
        rest = k > 1
        if np.any(rest):
            mean = np.cumsum(y)[k - 1] / k
            y0 = np.where(rest, np.clip((mean - self._bias) / self._gain, 0.0, 1.0), y0)
        yt: Array = simulate(self._inputs(0, n), self._params, dt=dt, y0=y0)
        return yt

    def _predict_to(self, e: int) -> None:
        """Simulate every candidate up to sample ``e`` (exclusive)."""
        if e <= self._n_pred:
            return
        if self._state is None:
            yt = self._start(e)
        else:
            k = self._n_pred - 1
            yt = simulate(self._inputs(k, e), self._params, dt=self.det.fit.dt, y0=self._state)
            yt = yt[:, 1:]
        self._state = yt[:, -1].copy()
        yt *= self._gain[:, None]
        yt += self._bias[:, None]
        self._pred = np.concatenate((self._pred, yt), axis=1)
        if self._out is not None:
            self._out[self._n_pred : e] = yt[0]
        self._n_pred = e

    def predict(self, n: int) -> None:
        """Simulate the segment's first ``n`` samples (all added), into ``out`` when given."""
        self._predict_to(n)

    def judge(self, s: int, e: int) -> WindowJudgement:
        """The verdict of the window ``[s, e)`` (segment samples; all added, ``e`` not
        before the last window's)."""
        det = self.det
        self._predict_to(max(e, min(e + self._lookahead, self._base + self._u.size)))
        c = max(0, e - self._context, self._base)
        o = self._base
        y_c, p_c = self._y[c - o : e - o], self._pred[0, c - o : e - o]
        found = find_signal_problems(y_c, p_c, min_spike=self._min_spike)
        w = slice(s - o, e - o)
        pr = SignalProblems(found.spikes[s - c :], found.frozen[s - c :],
                            found.repeat_probability, found.frozen_min_samples,
                            found.spike_threshold)  # fmt: skip
        mask = pr.mask
        y, pred = self._y[w], self._pred[:, w]
        nt = len(self._names)
        sigs = {k: pred[1 + i] - pred[0] for i, k in enumerate(self._names)}
        tsig = {k: (pred[1 + nt + 2 * j] - pred[0], pred[2 + nt + 2 * j] - pred[0])
                for j, k in enumerate(self._tol_names)}  # fmt: skip
        rw = judge_windows(
            np.where(mask, 0.0, y - pred[0]), sigs, det.noise, tolerance=tsig, mask=mask,
            envelope=det.envelope, u=self._u[w], y=y, window=e - s,
            false_alarm_rate=det.false_alarm_rate, min_power=det.min_power,
            max_masked=det.max_masked, threshold_scale=det.threshold_scale,
        )  # fmt: skip
        rw = _shifted(rw, s)
        self._trim(e)
        return WindowJudgement(rw, pr, pred[0].copy())

    def _trim(self, e: int) -> None:
        """Drop the samples no later window needs (one starts after ``e - window``)."""
        keep_from = max(0, e - max(self._context, self.det.window))
        drop = keep_from - self._base
        if drop > 0:
            self._u, self._y = self._u[drop:], self._y[drop:]
            self._pred = self._pred[:, drop:]
            self._base = keep_from


def _shifted(rw: RoutineWindows, s: int) -> RoutineWindows:
    """``rw`` with its bounds moved ``s`` samples on."""
    return replace(rw, bounds=rw.bounds + s)


class WindowTable:
    """One record's windows gathered into one :class:`RoutineWindows` as they are judged,
    in arrays of the record's number of windows (no object per window is kept).

    Parameters
    ----------
    n : int
        The record's number of windows.
    """

    def __init__(self, n: int) -> None:
        self.n = int(n)
        self._i = 0
        self._cols: dict[str, Any] = {}
        self._verdict: list[str] = []
        self._first: RoutineWindows | None = None

    def put(self, offset: int, j: WindowJudgement) -> None:
        """Window ``j`` of the segment that starts at record sample ``offset``."""
        rw = j.windows
        if self._first is None:
            self._first = rw
            n = self.n
            self._cols = {
                "bounds": np.empty((n, 2), rw.bounds.dtype),
                "energy": np.empty(n, rw.energy.dtype),
                "threshold": np.empty(n, rw.threshold.dtype),
                "usable": np.empty(n, rw.usable.dtype),
                "power": {k: np.empty(n, v.dtype) for k, v in rw.power.items()},
                "can_show": {k: np.empty(n, v.dtype) for k, v in rw.can_show.items()},
            }
        i, c = self._i, self._cols
        c["bounds"][i] = rw.bounds[0] + offset
        for k in ("energy", "threshold", "usable"):
            c[k][i] = getattr(rw, k)[0]
        for k in ("power", "can_show"):
            for name, v in getattr(rw, k).items():
                c[k][name][i] = v[0]
        self._verdict.append(j.verdict)
        self._i += 1

    def windows(self) -> RoutineWindows:
        """The windows put, in the order put (all ``n`` of them)."""
        first, c = self._first, self._cols
        if first is None or self._i != self.n:
            raise ValueError(f"{self._i} windows put of {self.n}")
        return RoutineWindows(
            c["bounds"], c["energy"], c["threshold"], c["usable"], tuple(self._verdict),
            c["power"], c["can_show"], first.false_alarm_rate, first.min_power,
        )  # fmt: skip
