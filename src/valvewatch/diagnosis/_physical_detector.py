"""Detection on routine data with the healthy physical model's residual.

:class:`PhysicalDetector` runs the paper's valve with the parameters identified from a
healthy record (:func:`identify_valve`) beside the valve, free from the start of each
segment, and judges every window with :func:`valvewatch.detection.judge_windows`, causally,
window by window (:class:`~valvewatch.diagnosis.SegmentJudge`: nothing in a window's verdict
depends on a sample after it, so the live monitor gives the verdicts ``detect`` gives):

* the **residual** is the measured position minus the healthy model's, over the samples
  that are not signal problems (:func:`valvewatch.detection.find_signal_problems`, spikes and
  frozen stretches found with the healthy prediction beside the window and the samples
  before it, up to four windows in all, with a spike at least six standard deviations of
  the training residual's noise);
* the **signatures** that tell whether a window can show a fault are the model's prediction
  with a fault of the target size (:data:`DEFAULT_TARGETS`: friction +2 % of stroke, an input
  offset of -3.75 % of the input span, -3 kPa on 20..100 kPa, stroke time x 1.5, time
  constant x 2) minus the healthy prediction, on the record's own input: the fault is taken
  to be present from before the record, and the prediction starts, like the healthy one, at
  the measured position;
* the **threshold** of each window comes from the healthy residual's noise model
  (:class:`valvewatch.detection.WindowNoise`, measured on the training record's residual)
  and from what a healthy valve may add within its declared tolerance
  (:class:`HealthyTolerance`: friction +-0.5 % of stroke of slow drift, plus two standard
  errors of each identified parameter).

Spikes and frozen stretches in the training record are found over the whole record and left
out of the identification (replaced by the first fit's prediction), of the noise model and
of the threshold scale's calibration; that is training's, unchanged.

**Input alignment.** The simulator's convention is that ``u[k]``, held over
``[t_k, t_k+1)``, moves the stem to ``y[k+1]``. A historian that keeps the value at each
sample instant every 10 s records a controller output that changed many times within the
interval; the stem at ``t_k+1`` then follows the output near ``t_k+1``, ``u[k+1]``, much
better than ``u[k]``. :meth:`PhysicalDetector.train` identifies the valve both ways
(``input_advance`` 0 and 1 sample) and keeps the one whose residual is smaller; an average
over the interval (a historian's mean) belongs to the first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError
from .._rng import RngLike
from ..detection import (
    ExcitationReport,
    OperatingEnvelope,
    RoutineWindows,
    SignalProblems,
    WindowNoise,
    excitation_report,
    find_signal_problems,
    judge_windows,
    segment_windows,
)
from ._forward import Candidate, Segment, predict_segments
from ._identify import PhysicalFit, identify_valve
from ._result import Diagnosis
from ._stops import travel_stop_windows
from ._targets import DEFAULT_TARGETS, FaultTarget, HealthyTolerance

__all__ = [
    "DEFAULT_TARGETS",
    "FaultTarget",
    "HealthyTolerance",
    "PhysicalDetector",
    "PhysicalJudgement",
    "advance_input",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PhysicalJudgement:
    """What :meth:`PhysicalDetector.judge` found in a record.

    Attributes
    ----------
    windows : RoutineWindows
        The verdict of every window, its energy, threshold, power and can-show per kind.
    residual, prediction : ndarray of shape (n,)
        Measured minus predicted healthy position, and the prediction.
    problems : SignalProblems
        Spikes and frozen stretches.
    """

    windows: RoutineWindows
    residual: Array
    prediction: Array
    problems: SignalProblems

    def summary(self) -> dict[str, Any]:
        """The windows' summary and the signal problems' counts."""
        s = self.windows.summary()
        s["signal_problems"] = self.problems.summary()
        return s


def _segments(n: int, segments: Sequence[tuple[int, int]] | None) -> list[tuple[int, int]]:
    segs = [(0, n)] if segments is None else [(int(a), int(b)) for a, b in segments]
    if not segs or any(not (0 <= a < b <= n) for a, b in segs):
        raise ParameterError(f"The 'segments' must be ranges inside 0..{n}. Got {segments!r}.")
    return segs


def _predict(
    u: Array, y: Array, dt: float, candidates: list[Candidate], segs: list[tuple[int, int]]
) -> Array:
    """(n_candidates, n) predictions, each segment started from its measured position."""
    pieces = predict_segments([Segment(u[a:b], y[a:b]) for a, b in segs], candidates, dt)
    if segs == [(0, y.size)]:  # one segment, the whole record: no copy of it
        return pieces[0]
    out = np.tile(y, (len(candidates), 1))
    for (a, b), piece in zip(segs, pieces, strict=True):
        out[:, a:b] = piece
    return out


def _clean(u: Array, y: Array, dt: float, fit: PhysicalFit, segs: list[tuple[int, int]],
           ) -> tuple[Array, SignalProblems, Array]:  # fmt: skip
    """First prediction, the signal problems it shows, and the record with them replaced."""
    yhat0 = _predict(u, y, dt, [fit.candidate()], segs)[0]
    problems = find_signal_problems(y, yhat0)
    return yhat0, problems, np.where(problems.mask, yhat0, y)


def _runs(r: Array, keep: NDArray[np.bool_], segs: list[tuple[int, int]]) -> list[Array]:
    """The residual's stretches without masked samples, within the segments."""
    out = []
    for a, b in segs:
        k = np.r_[False, keep[a:b], False]
        e = np.diff(k.astype(np.int8))
        for s, t in zip(np.flatnonzero(e == 1), np.flatnonzero(e == -1), strict=True):
            if t - s >= 2:
                out.append(r[a + s : a + t])
    return out


def advance_input(u: Array, advance: int, segs: list[tuple[int, int]]) -> Array:
    """The input moved ``advance`` samples earlier within each segment (the last held)."""
    if advance == 0:
        return u
    out = u.copy()
    for a, b in segs:
        out[a : b - advance] = u[a + advance : b]
        out[b - advance : b] = u[b - 1]
    return out


def _identified(
    u: Array, y: Array, dt: float, segs: list[tuple[int, int]],
    input_range_kpa: tuple[float, float], rng: RngLike,
) -> PhysicalFit:  # fmt: skip
    """The valve identified twice: on the record, then with its signal problems replaced."""
    first = identify_valve(u, y, dt, input_range_kpa=input_range_kpa, segments=segs, rng=rng)
    _, problems, y_clean = _clean(u, y, dt, first, segs)
    if not problems.mask.any():
        return first
    return identify_valve(u, y_clean, dt, input_range_kpa=input_range_kpa, segments=segs, rng=rng)


def _check_signals(u: ArrayLike, y: ArrayLike) -> tuple[Array, Array]:
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim != 1 or ua.shape != ya.shape or ua.size < 8:
        raise ParameterError(
            f"The 'u' and 'y' arguments must be 1-D of one length >= 8. Got {ua.shape}, {ya.shape}."
        )
    if not (np.all(np.isfinite(ua)) and np.all(np.isfinite(ya))):
        raise ParameterError("The 'u' and 'y' arguments contain NaN or infinite values.")
    return ua, ya


_TOLERANCE = HealthyTolerance()

#: Samples a record's judge is given, and simulates, at a time (the numbers do not depend
#: on it; a long record's memory and its number of simulations do).
_BLOCK = 2**14


@dataclass(frozen=True, eq=False)
class PhysicalDetector:
    """The healthy physical model's residual, judged window by window (module notes).

    Make one with :meth:`train`; :meth:`judge` gives every window of a record its verdict.

    Attributes
    ----------
    fit : PhysicalFit
        The healthy valve.
    noise : WindowNoise
        The healthy residual's noise model (variance bound, autocorrelation).
    envelope : OperatingEnvelope
        Where the training record went.
    targets : tuple of FaultTarget
        The faults each window is asked to be able to show.
    tolerance : HealthyTolerance
        What a healthy valve may differ by.
    window, false_alarm_rate, min_power, max_masked
        As in :func:`valvewatch.detection.judge_windows`.
    input_advance : int
        0 or 1: the input sample that drives each step (module notes).
    threshold_scale : float
        Factor (>= 1) on the thresholds from the training windows (module notes).
    """

    fit: PhysicalFit
    noise: WindowNoise
    envelope: OperatingEnvelope
    targets: tuple[FaultTarget, ...] = DEFAULT_TARGETS
    tolerance: HealthyTolerance = _TOLERANCE
    window: int = 160
    false_alarm_rate: float = 0.01
    min_power: float = 0.9
    max_masked: float = 0.1
    input_advance: int = 0
    threshold_scale: float = 1.0

    def __post_init__(self) -> None:
        names = [t.name for t in self.targets]
        if not names or len(set(names)) != len(names):
            raise ParameterError(
                f"The targets of a PhysicalDetector need distinct names. Got {names}."
            )
        if not (isinstance(self.window, int) and self.window >= 2):
            raise ParameterError(f"The 'window' must be an integer >= 2. Got {self.window!r}.")
        if self.input_advance not in (0, 1):
            raise ParameterError(f"The 'input_advance' must be 0 or 1. Got {self.input_advance!r}.")

    @classmethod
    def train(
        cls,
        u: ArrayLike,
        y: ArrayLike,
        dt: float,
        *,
        segments: Sequence[tuple[int, int]] | None = None,
        fit: PhysicalFit | None = None,
        input_range_kpa: tuple[float, float] = (20.0, 100.0),
        window: int = 160,
        false_alarm_rate: float = 0.01,
        targets: Sequence[FaultTarget] = DEFAULT_TARGETS,
        tolerance: HealthyTolerance = _TOLERANCE,
        envelope_margin: float = 0.15,
        rng: RngLike = 0,
        input_unit: str = "kPa",
    ) -> PhysicalDetector:
        """Identify the healthy valve on a record and measure its residual's noise.

        Without ``fit`` the valve is identified twice, on the record and then on the record
        with the spikes and frozen stretches that the first fit shows replaced by its
        prediction, for either input alignment (module notes); the alignment with the
        smaller residual is kept. The noise model is the residual's over the samples that
        are not signal problems.
        """
        ua, ya = _check_signals(u, y)
        segs = _segments(ua.size, segments)
        if fit is not None:
            return cls._trained(ua, ya, dt, segs, fit, 0, targets, tolerance, window,
                                false_alarm_rate, envelope_margin)  # fmt: skip
        tried = []
        for advance in (0, 1):
            f = _identified(advance_input(ua, advance, segs), ya, dt, segs, input_range_kpa, rng)
            f = replace(f, input_unit=input_unit)
            tried.append(cls._trained(ua, ya, dt, segs, f, advance, targets, tolerance, window,
                                      false_alarm_rate, envelope_margin))  # fmt: skip
        return min(tried, key=lambda d: d.threshold_scale * d.noise.variance)

    @classmethod
    def _trained(
        cls, u: Array, y: Array, dt: float, segs: list[tuple[int, int]], fit: PhysicalFit,
        advance: int, targets: Sequence[FaultTarget], tolerance: HealthyTolerance, window: int,
        false_alarm_rate: float, envelope_margin: float,
    ) -> PhysicalDetector:  # fmt: skip
        """The detector of one fit and alignment: noise model, envelope, threshold scale."""
        ua = advance_input(u, advance, segs)
        _, problems, y_clean = _clean(ua, y, dt, fit, segs)
        yhat = _predict(ua, y_clean, dt, [fit.candidate()], segs)[0]
        keep = ~problems.mask
        noise = WindowNoise.from_residuals(_runs(y - yhat, keep, segs), window)
        envelope = OperatingEnvelope.from_training(
            ua[keep], y[keep], quantile=0.0, margin=envelope_margin, max_outside=0.5
        )
        det = cls(fit, noise, envelope, tuple(targets), tolerance, int(window),
                  float(false_alarm_rate), input_advance=advance)  # fmt: skip
        return replace(det, threshold_scale=det._scale(u, y, dt, segs))

    def _scale(self, u: Array, y: Array, dt: float, segs: list[tuple[int, int]]) -> float:
        """The factor by which healthy windows' energies exceed the noise model's quantiles.

        Over windows every quarter window of the training record, without the tolerance
        (the training record is the identified valve itself): the ``1 - false_alarm_rate``
        order statistic of energy / threshold (the largest with fewer windows than that
        needs), at least 1.
        """
        yhat, sigs, _, problems = self.predictions(u, y, dt, segs)
        w = judge_windows(np.where(problems.mask, 0.0, y - yhat), sigs, self.noise,
                          mask=problems.mask, window=self.window,
                          step=max(1, self.window // 4), segments=segs,
                          false_alarm_rate=self.false_alarm_rate)  # fmt: skip
        ok = w.usable >= (1.0 - self.max_masked) * self.window
        ratios = np.sort(w.energy[ok] / w.threshold[ok])
        if ratios.size == 0:
            return 1.0
        k = math.ceil((ratios.size + 1) * (1.0 - self.false_alarm_rate))
        return max(1.0, float(ratios[min(k, ratios.size) - 1]))

    def _check_dt(self, dt: float) -> None:
        if not (isinstance(dt, int | float) and abs(dt - self.fit.dt) <= 1e-9 * self.fit.dt):
            raise ParameterError(
                f"The record's sample time ({dt!r} s) differs from the one the detector was "
                f"trained at ({self.fit.dt:g} s): its noise model holds at that one only."
            )

    def predictions(
        self,
        u: ArrayLike,
        y: ArrayLike,
        dt: float,
        segments: Sequence[tuple[int, int]] | None = None,
    ) -> tuple[Array, dict[str, Array], dict[str, tuple[Array, Array]], SignalProblems]:
        """The healthy prediction, the target faults' and the tolerance's signatures, and
        the record's signal problems (all of the record's length)."""
        ua, ya = _check_signals(u, y)
        self._check_dt(dt)
        segs = _segments(ua.size, segments)
        ua = advance_input(ua, self.input_advance, segs)
        _, problems, y_clean = _clean(ua, ya, dt, self.fit, segs)
        tol = self.tolerance.candidates(self.fit)
        cands = [self.fit.candidate(), *(t.candidate(self.fit) for t in self.targets)]
        cands += [c for pair in tol.values() for c in pair]
        pred = _predict(ua, y_clean, dt, cands, segs)
        nt = len(self.targets)
        sigs = {t.name: pred[1 + i] - pred[0] for i, t in enumerate(self.targets)}
        tsig = {k: (pred[1 + nt + 2 * j] - pred[0], pred[2 + nt + 2 * j] - pred[0])
                for j, k in enumerate(tol)}  # fmt: skip
        return pred[0], sigs, tsig, problems

    def judge(
        self, u: ArrayLike, y: ArrayLike, dt: float, *,
        segments: Sequence[tuple[int, int]] | None = None, step: int | None = None,
    ) -> PhysicalJudgement:  # fmt: skip
        """Every window's verdict: normal, faulty, not enough excitation, outside the trained
        envelope or signal problem.

        Each segment is judged window by window by a :class:`SegmentJudge`, causally (its
        module notes): a window's verdict depends on no sample after it, so the live
        monitor, fed the same samples, gives it the same one.
        """
        from ._segment_judge import SegmentJudge, WindowTable

        ua, ya = _check_signals(u, y)
        self._check_dt(dt)
        segs = _segments(ua.size, segments)
        yhat = ya.copy()
        spikes, frozen = np.zeros(ua.size, bool), np.zeros(ua.size, bool)
        bounds = [segment_windows(b - a, self.window, step) for a, b in segs]
        table = WindowTable(sum(len(w) for w in bounds))
        repeat, threshold, lengths = [], [], []
        for (a, b), wins in zip(segs, bounds, strict=True):
            sj = SegmentJudge(self, lookahead=_BLOCK, out=yhat[a:b])
            fed = 0
            for s, e in wins:
                if fed < e:  # the next block of samples (the judge keeps only a context)
                    nxt = min(b - a, int(e) + _BLOCK)
                    sj.add(ua[a + fed : a + nxt], ya[a + fed : a + nxt])
                    fed = nxt
                j = sj.judge(int(s), int(e))
                spikes[a + s : a + e] |= j.problems.spikes
                frozen[a + s : a + e] |= j.problems.frozen
                p = j.problems
                repeat.append(p.repeat_probability)
                threshold.append(p.spike_threshold)
                if p.frozen_min_samples is not None:
                    lengths.append(p.frozen_min_samples)
                table.put(a, j)
            if fed < b - a:  # samples after the last whole window: predicted as before
                sj.add(ua[a + fed : b], ya[a + fed : b])
            sj.predict(b - a)
        w = table.windows() if table.n else _no_windows(self)
        problems = SignalProblems(
            spikes, frozen,
            float(np.median(repeat)) if repeat else 1.0,
            min(lengths) if lengths else None,
            float(np.median(threshold)) if threshold else 0.0,
        )  # fmt: skip
        return PhysicalJudgement(w, ya - yhat, yhat, problems)

    def diagnose(
        self,
        u: ArrayLike,
        y: ArrayLike,
        dt: float,
        judgement: PhysicalJudgement,
        *,
        segments: Sequence[tuple[int, int]] | None = None,
        max_windows: int = 25,
    ) -> Diagnosis | None:
        """Which fault, from the windows ``judgement`` calls faulty (None: none is).

        The first ``max_windows`` faulty windows and the windows where the healthy stem rests
        at a travel stop (:func:`travel_stop_windows`) are diagnosed together as one fault
        (:func:`diagnose_record`, its onset fitted in the first run), on the input as the
        detector aligns it and with the signal problems replaced by the healthy prediction.
        """
        ua, ya = _check_signals(u, y)
        segs = _segments(ua.size, segments)
        w = judgement.windows
        flagged = [(int(a), int(b)) for (a, b), f in zip(w.bounds, w.faulty, strict=True) if f]
        if not flagged:
            return None
        ua = advance_input(ua, self.input_advance, segs)
        yc = np.where(judgement.problems.mask, judgement.prediction, ya)
        stops = travel_stop_windows(ua, yc, dt, self.fit, window=self.window, segments=segs)
        from ._diagnose import diagnose_record  # scipy.stats: only for flagged windows

        return diagnose_record(ua, yc, dt, self.fit, flagged[:max_windows] + stops,
                               context=self.window, segments=segs)  # fmt: skip

    def report(
        self, u: ArrayLike, y: ArrayLike, dt: float,
        segments: Sequence[tuple[int, int]] | None = None,
    ) -> ExcitationReport:  # fmt: skip
        """What a record (the training record, typically) can show."""
        j = self.judge(u, y, dt, segments=segments)
        s = j.windows.summary()
        keep = ~j.problems.mask
        noise = math.sqrt(self.noise.variance)
        return excitation_report(np.asarray(u)[keep], np.asarray(y)[keep], dt,
                                 prediction=j.prediction[keep], noise_std=noise,
                                 stroke_time_s=self.fit.stroke_time_s,
                                 time_constant_s=self.fit.time_constant_s,
                                 can_show=s["can_show_fraction"])  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict (the proposed ``routine`` section of a model file)."""
        return {
            "kind": "physical_detector", "version": 1, "fit": self.fit.to_dict(),
            "noise": self.noise.to_dict(), "envelope": self.envelope.to_dict(),
            "targets": [[t.kind, t.size, t.name] for t in self.targets],
            "tolerance": {k: getattr(self.tolerance, k) for k in
                          ("friction", "offset", "stroke_time", "time_constant",
                           "standard_errors")},
            "window": self.window, "false_alarm_rate": self.false_alarm_rate,
            "min_power": self.min_power, "max_masked": self.max_masked,
            "input_advance": self.input_advance, "threshold_scale": self.threshold_scale,
        }  # fmt: skip

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PhysicalDetector:
        """Read :meth:`to_dict`'s dict back, checking kind, version and every part."""
        if not isinstance(d, dict) or d.get("kind") != "physical_detector":
            raise ModelFileError("A physical detector must have kind 'physical_detector'.")
        if d.get("version") != 1:
            raise ModelFileError(
                f"Physical detector version {d.get('version')!r} is not supported."
            )
        try:
            return cls(
                PhysicalFit.from_dict(d["fit"]), WindowNoise.from_dict(d["noise"]),
                OperatingEnvelope.from_dict(d["envelope"]),
                tuple(FaultTarget(str(k), float(s), str(n)) for k, s, n in d["targets"]),
                HealthyTolerance(**d["tolerance"]), int(d["window"]),
                float(d["false_alarm_rate"]), float(d["min_power"]), float(d["max_masked"]),
                int(d["input_advance"]), float(d["threshold_scale"]),
            )  # fmt: skip
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"The physical detector is invalid: {exc}") from None


def _no_windows(det: PhysicalDetector) -> RoutineWindows:
    """The judgement of a record with no whole window."""
    z = np.zeros(0)
    never = {t.name: np.zeros(0, bool) for t in det.targets}
    return RoutineWindows(np.zeros((0, 2), np.int64), z, z, np.zeros(0, np.int64), (),
                          {t.name: z for t in det.targets}, never, det.false_alarm_rate,
                          det.min_power)  # fmt: skip
