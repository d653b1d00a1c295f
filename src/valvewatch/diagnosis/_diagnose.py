"""Which fault, and how big: every hypothesis fitted to a faulty stretch, ranked by BIC.

The fit
-------
For each hypothesis of :data:`~valvewatch.diagnosis.HYPOTHESES` its one parameter is
found by a coarse grid (one batched simulation per segment) followed by
:func:`scipy.optimize.least_squares` inside the two grid cells around the best grid
point, with a forward-difference Jacobian of step 1e-3 (the model is piecewise smooth).
Every segment of a record is simulated from its own first measured sample; the residuals
of all segments are pooled (one fault for the whole record).

Its uncertainty: ``var(x) = s^2 / (J^T J) * n / n_eff`` with ``s^2 = RSS / (n - 1)`` and
``n_eff`` the AR(1) effective sample size of that hypothesis's residual; 95 % normal
interval in ``x``, mapped to the reported size.

The ranking
-----------
BIC with an effective sample size: ``BIC = n_eff ln(RSS / n) + k ln(n_eff)``, where ``k``
is 0 for the healthy model and 1 for a fault, and ``n_eff`` is one number for all
hypotheses: the effective sample size of the residual of the hypothesis with the smallest
RSS (autocorrelated residuals carry less information than ``n`` white samples; a common
``n_eff`` keeps the scores comparable). Probabilities are the BIC weights
``exp(-BIC/2)`` normalised over the hypotheses (equal prior). Hypotheses whose
probability is at least 1/20 of the best's are reported as indistinguishable from it on
this record (:attr:`Diagnosis.group`).

Onset
-----
Once present, an input offset ``o`` and a position-sensor bias ``b = o`` are the same
model wherever the stem stays off its travel limits: the valve sees only ``d - y``.
What tells them apart is the onset: a biased sensor jumps at once, while an offset moves
the stem with its own dynamics, or not at all until the next input change. With
``onset=True`` each fault hypothesis has a second parameter, the sample ``k0`` at which it
begins (the healthy valve runs before it), chosen from candidates found on the healthy
model's residual: the first sample where it exceeds 4 healthy rms with a 5-sample mean
above 3, and the variance change point of the squared residual (the ``k`` minimising
``k ln(mean r^2[:k]) + (n - k) ln(mean r^2[k:])``), each with samples back from it
(a valve fault shows only at the first motion after its onset), and 0. The size fitted as
if the fault acted throughout selects the onset (grid cells around it, the RSS between
cells by a parabola); all sizes are then searched at that onset and refined. The onset
counts as a parameter in the BIC.

Unknown fault
-------------
The best hypothesis's residual energy per sample is compared with the healthy valve's
(``PhysicalFit.residual_rms``): ``R = (RSS_best / n) / rms_healthy^2``. Under a correct
hypothesis ``R`` is a ratio of two variance estimates, F-distributed with
``(n_eff, n_eff_healthy)`` degrees of freedom. The diagnosis is "unknown fault" when
``R`` exceeds both the F distribution's ``1 - alpha`` quantile (``alpha`` = 0.001) and
``min_ratio`` (1.25, which absorbs the small error of the healthy parameters).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.stats import f as f_dist

from .._errors import ParameterError
from ._forward import Candidate, Segment, check_record, predict_segments, predict_with_onset
from ._hypotheses import HYPOTHESES, HypothesisKind
from ._identify import DIFF_STEP, Z95, PhysicalFit, check_input_range, effective_samples

__all__ = [
    "Diagnosis",
    "Hypothesis",
    "diagnose",
    "diagnose_detection",
    "diagnose_record",
    "merge_windows",
]

log = logging.getLogger(__name__)

Array = NDArray[np.float64]
MIN_SEGMENT = 20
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
        ``onset=False``, None: the fault acts throughout).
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

    def to_dict(self) -> dict[str, Any]:
        """``{"fault", "score", "probability", "size", "unit", "interval", "baseline"}``."""
        return {
            "fault": self.fault,
            "score": self.score,
            "probability": self.probability,
            "size": self.size,
            "unit": self.unit,
            "interval": None if self.interval is None else list(self.interval),
            "baseline": self.baseline,
            "onset": self.onset,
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
        healthy level (see the module notes).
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


def _predict_all(
    segs: Sequence[Segment],
    before: Candidate,
    before_pred: Array,
    cands: Sequence[Candidate],
    onset: int,
    dt: float,
) -> list[Array]:
    """Predictions per segment; the fault starts at ``onset`` of the first segment."""
    if onset <= 0:
        return predict_segments(segs, cands, dt)
    first = predict_with_onset(segs[0], before, cands, onset, dt, before_prediction=before_pred)
    return [first, *predict_segments(segs[1:], cands, dt)]


def _onsets(seg: Segment, before_pred: Array, healthy: PhysicalFit) -> list[int]:
    """Candidate onsets of a fault in a segment (see the module notes)."""
    r2 = (seg.y - before_pred) ** 2
    sig = healthy.residual_rms
    a = np.sqrt(r2)
    run = np.convolve(a, np.ones(5) / 5, mode="full")[4 : 4 + a.size]  # mean of a[k:k+5]
    hit = np.flatnonzero((a > 4 * sig) & (run > 3 * sig))
    out = {0}
    if hit.size:
        k = int(hit[0])
        out |= {max(k - j, 0) for j in (0, 1, 2, 3, 5, 8, 12, 18, 27, 40, 60, 90, 135, 200)}
    # variance change point of the healthy residual: small faults never cross 4 sigma
    n = r2.size
    if n >= 40:
        c = np.cumsum(r2)
        ks = np.arange(10, n - 10)
        left = c[ks - 1] / ks
        right = (c[-1] - c[ks - 1]) / (n - ks)
        eps = 1e-3 * sig**2
        cost = ks * np.log(left + eps) + (n - ks) * np.log(right + eps)
        kc = int(ks[np.argmin(cost)])
        if right[kc - 10] > left[kc - 10]:
            out |= {max(kc - j, 0) for j in (0, 3, 8, 15, 30, 60)}
    return sorted(out)


def _parabola_min(rss: Array) -> float:
    """Minimum of a parabola through the smallest value of an evenly spaced grid and its
    neighbours: the RSS between grid points, so that onsets compare at their best sizes."""
    i = int(np.argmin(rss))
    if i == 0 or i == rss.size - 1:
        return float(rss[i])
    a, b, c = float(rss[i - 1]), float(rss[i]), float(rss[i + 1])
    curv = a - 2 * b + c
    if curv <= 0:
        return b
    return max(b - (c - a) ** 2 / (8 * curv), 0.0)


def _fit_one(
    kind: HypothesisKind,
    healthy: PhysicalFit,
    segs: Sequence[Segment],
    y_all: Array,
    dt: float,
    onsets: Sequence[int],
    before_pred: Array,
) -> tuple[float, Array, float, int]:
    """Fit one hypothesis; return ``(x, residual, se_x, onset)``."""
    before = healthy.candidate()
    if kind.n_params == 0:
        pred = np.concatenate([p[0] for p in predict_segments(segs, [before], dt)])
        return math.nan, pred - y_all, math.nan, 0
    lo, hi = kind.bounds(healthy)
    grid = np.clip(kind.grid(healthy), lo, hi)
    cands = [kind.candidate(healthy, float(x)) for x in grid]

    def grid_rss(k0: int, idx: slice) -> Array:
        preds = _predict_all(segs, before, before_pred, cands[idx], k0, dt)
        return np.asarray(
            sum(np.sum((p - s.y) ** 2, axis=1) for p, s in zip(preds, segs, strict=True))
        )

    # the size fitted as if the fault acted throughout is close to the true size: it
    # picks the onset among sizes near it, then all sizes are searched at that onset
    rss0 = grid_rss(0, slice(None))
    best = (float(rss0.min()), int(np.argmin(rss0)), 0)
    if len(onsets) > 1:
        j0, j1 = max(best[1] - 3, 0), min(best[1] + 4, grid.size)
        best = (_parabola_min(grid_rss(0, slice(j0, j1))), best[1], 0)
        for k0 in onsets[1:]:
            rss = grid_rss(k0, slice(j0, j1))
            m = _parabola_min(rss)
            if m < best[0]:
                best = (m, j0 + int(np.argmin(rss)), k0)
        if best[2] > 0:
            rss = grid_rss(best[2], slice(None))
            best = (float(rss.min()), int(np.argmin(rss)), best[2])
    _, i, onset = best
    a = float(grid[max(i - 1, 0)])
    b = float(grid[min(i + 1, grid.size - 1)])
    if a == b:
        a, b = lo, hi

    def fun(x: Array) -> Array:
        c = kind.candidate(healthy, float(x[0]))
        preds = _predict_all(segs, before, before_pred, [c], onset, dt)
        return np.concatenate([p[0] for p in preds]) - y_all

    x0 = min(max(float(grid[i]), a + 1e-12), b - 1e-12)
    res = least_squares(fun, np.array([x0]), bounds=([a], [b]), diff_step=DIFF_STEP, max_nfev=60)
    r = np.asarray(res.fun, dtype=np.float64)
    n = r.size
    jtj = float(np.sum(np.asarray(res.jac, dtype=np.float64) ** 2))
    s2 = float(r @ r) / max(n - 1, 1)
    se = math.sqrt(s2 / jtj * n / effective_samples(r)) if jtj > 0 else math.inf
    return float(res.x[0]), r, se, onset


def _diagnose_segments(
    segs: list[Segment],
    bounds: tuple[tuple[int, int], ...],
    dt: float,
    healthy: PhysicalFit,
    alpha: float,
    min_ratio: float,
    onset: bool,
    offset: int,
) -> Diagnosis:
    y_all = np.concatenate([s.y for s in segs])
    n = int(y_all.size)
    before_pred = predict_segments(segs[:1], [healthy.candidate()], dt)[0][0]
    onsets = _onsets(segs[0], before_pred, healthy) if onset else [0]
    fits = [(k, *_fit_one(k, healthy, segs, y_all, dt, onsets, before_pred)) for k in HYPOTHESES]
    rss = np.array([float(r @ r) for _, _, r, _, _ in fits])
    rss = np.maximum(rss, 1e-300)
    ibest = int(np.argmin(rss))
    n_eff = effective_samples(fits[ibest][2])
    n_par = np.array([k.n_params + (onset and k.n_params > 0) for k, *_ in fits])
    bic = n_eff * np.log(rss / n) + n_par * math.log(n_eff)
    w = np.exp(-(bic - bic.min()) / 2)
    prob = w / w.sum()
    hyps = []
    for (k, x, r, se, k0), score, p in zip(fits, bic, prob, strict=True):
        if k.n_params == 0:
            size, interval = None, None
        else:
            lo, hi = k.bounds(healthy)
            size = k.size(healthy, x)
            xl = max(x - Z95 * se, lo) if math.isfinite(se) else lo
            xh = min(x + Z95 * se, hi) if math.isfinite(se) else hi
            interval = (k.size(healthy, xl), k.size(healthy, xh))
        hyps.append(
            Hypothesis(
                fault=k.kind,
                size=size,
                unit=k.unit,
                interval=interval,
                baseline=k.baseline(healthy),
                score=float(score),
                probability=float(p),
                residual_rms=math.sqrt(float(r @ r) / n),
                value=x,
                sentence=k.sentence(healthy, size if size is not None else math.nan),
                prediction=r + y_all,
                onset=(offset + k0) if onset and k.n_params > 0 else None,
            )
        )
    hyps.sort(key=lambda h: h.score)
    ratio = (hyps[0].residual_rms / healthy.residual_rms) ** 2
    bound = max(float(f_dist.ppf(1 - alpha, n_eff, healthy.n_effective)), min_ratio)
    diag = Diagnosis(
        hypotheses=tuple(hyps),
        healthy=healthy,
        unknown=bool(ratio > bound),
        residual_ratio=float(ratio),
        ratio_bound=bound,
        n_samples=n,
        n_effective=float(n_eff),
        segments=bounds,
    )
    log.info("diagnosis over %d samples: %s", n, diag.describe())
    return diag


def _check_healthy(healthy: object, input_range_kpa: object) -> PhysicalFit:
    if not isinstance(healthy, PhysicalFit):
        raise ParameterError(
            "The 'healthy' argument must be a PhysicalFit (from identify_valve or "
            f"PhysicalFit.from_dict). Got {type(healthy).__name__}."
        )
    if input_range_kpa is not None:
        lo, hi = check_input_range(input_range_kpa)
        if (lo, hi) != (healthy.input_low_kpa, healthy.input_high_kpa):
            raise ParameterError(
                f"The 'input_range_kpa' parameter ({lo:g}, {hi:g}) differs from the range "
                f"the healthy valve was identified with ({healthy.input_low_kpa:g}, "
                f"{healthy.input_high_kpa:g})."
            )
    return healthy


def _check_test(alpha: object, min_ratio: object) -> tuple[float, float]:
    if not (isinstance(alpha, float | int) and 0 < alpha < 1):
        raise ParameterError(f"The 'alpha' parameter must lie in (0, 1). Got {alpha!r} instead.")
    if not (isinstance(min_ratio, float | int) and math.isfinite(min_ratio) and min_ratio >= 1):
        raise ParameterError(
            f"The 'min_ratio' parameter must be a number >= 1. Got {min_ratio!r} instead."
        )
    return float(alpha), float(min_ratio)


def diagnose(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    healthy: PhysicalFit,
    *,
    input_range_kpa: tuple[float, float] | None = None,
    alpha: float = 1e-3,
    min_ratio: float = 1.25,
    onset: bool = False,
) -> Diagnosis:
    """Fit every fault hypothesis to one faulty stretch and rank them.

    Parameters
    ----------
    u : array_like of shape (n_samples,)
        Valve input, normalised 0..1 over the input range.
    y : array_like of shape (n_samples,)
        Measured stem position, fraction of stroke.
    dt : float
        Sample time, s.
    healthy : PhysicalFit
        The healthy valve (:func:`identify_valve` on healthy data).
    input_range_kpa : (float, float), optional
        Input range, kPa; must equal the healthy fit's (which is used when omitted;
        the paper's valve: 20..100 kPa).
    alpha : float
        Level of the "unknown fault" test (see the module notes).
    min_ratio : float
        Smallest residual energy ratio to the healthy level called "unknown fault".
    onset : bool
        False (default): every fault acts from the first sample. True: the stretch may
        begin healthy; each fault's onset is fitted too (see the module notes), which
        separates faults that are equivalent once present (an input offset and a
        position-sensor bias) by what happens at the onset.

    Returns
    -------
    Diagnosis

    Raises
    ------
    ParameterError
        On signals that are not 1-D of one length, shorter than 20 samples, not
        finite, or on a bad ``dt``, ``healthy``, ``input_range_kpa``, ``alpha`` or
        ``min_ratio``.
    """
    ua, ya = check_record(u, y, dt, min_samples=MIN_SEGMENT)
    h = _check_healthy(healthy, input_range_kpa)
    a, m = _check_test(alpha, min_ratio)
    return _diagnose_segments(
        [Segment(ua, ya)], ((0, ua.size),), float(dt), h, a, m, bool(onset), 0
    )


def merge_windows(
    windows: Sequence[tuple[int, int]] | ArrayLike, n_samples: int
) -> tuple[tuple[int, int], ...]:
    """Merge overlapping or touching windows ``(start, stop)`` into runs, sorted.

    Raises
    ------
    ParameterError
        If a window is empty or reaches outside ``0..n_samples``.
    """
    arr = np.asarray(windows)
    if arr.size == 0:
        return ()
    if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.integer):
        raise ParameterError(
            "The 'windows' must be a sequence of integer pairs (start, stop). "
            f"Got an array of shape {arr.shape} and type {arr.dtype}."
        )
    runs: list[list[int]] = []
    for a, b in sorted((int(a), int(b)) for a, b in arr):
        if not (0 <= a < b <= n_samples):
            raise ParameterError(
                f"The 'windows' must be ranges (start, stop) with 0 <= start < stop <= "
                f"{n_samples}. Got ({a}, {b})."
            )
        if runs and a <= runs[-1][1]:
            runs[-1][1] = max(runs[-1][1], b)
        else:
            runs.append([a, b])
    return tuple((a, b) for a, b in runs)


def _check_segments(
    segments: Sequence[tuple[int, int]] | None, n: int
) -> tuple[tuple[int, int], ...]:
    if segments is None:
        return ((0, n),)
    out = []
    last = 0
    for seg in segments:
        a, b = (int(v) for v in seg)
        if not (last <= a < b <= n):
            raise ParameterError(
                f"The 'segments' must be increasing, non-overlapping ranges inside 0..{n}. "
                f"Got ({a}, {b})."
            )
        out.append((a, b))
        last = b
    return tuple(out)


def diagnose_record(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    healthy: PhysicalFit,
    windows: Sequence[tuple[int, int]] | ArrayLike,
    *,
    input_range_kpa: tuple[float, float] | None = None,
    alpha: float = 1e-3,
    min_ratio: float = 1.25,
    context: int = 0,
    segments: Sequence[tuple[int, int]] | None = None,
) -> Diagnosis | None:
    """Diagnose the flagged windows of a whole record as one fault.

    Overlapping or touching windows are merged into runs, and runs are cut where a
    contiguous segment of the record ends (a gap in time); each run is simulated from its
    own first measured sample and the residuals of all runs are pooled.

    Parameters
    ----------
    u, y : array_like of shape (n_samples,)
        The whole record: normalised input and measured position.
    dt : float
        Sample time, s.
    healthy : PhysicalFit
        The healthy valve.
    windows : sequence of (start, stop)
        Sample ranges judged faulty (for example the faulty windows of a
        :class:`~valvewatch.detection.DetectionResult`).
    input_range_kpa, alpha, min_ratio
        As in :func:`diagnose`.
    context : int
        Samples before the first run added to it (clipped at the record's start). With
        ``context > 0`` the fault's onset is fitted (``diagnose(..., onset=True)``) in
        the first run, which then usually holds the onset: the window where a fault
        begins is often flagged only once the fault has grown or the valve has moved.
        The context never reaches back across the start of the run's segment.
    segments : sequence of (start, stop), optional
        Contiguous stretches of the record (default: all of it), as in
        :func:`valvewatch.detection.detect`; no run is simulated across a gap.

    Returns
    -------
    Diagnosis or None
        None when there are no windows.
    """
    ua, ya = check_record(u, y, dt, min_samples=1)
    h = _check_healthy(healthy, input_range_kpa)
    a, m = _check_test(alpha, min_ratio)
    if not (isinstance(context, int) and not isinstance(context, bool) and context >= 0):
        raise ParameterError(
            f"The 'context' parameter must be a non-negative integer. Got {context!r} instead."
        )
    runs = merge_windows(windows, ua.size)
    if not runs:
        return None
    segs_ = _check_segments(segments, ua.size)
    cut = [(max(a, s0), min(b, s1)) for a, b in runs for s0, s1 in segs_ if a < s1 and s0 < b]
    if not cut:
        return None
    if context:
        s0 = next(s for s, e in segs_ if s <= cut[0][0] < e)
        cut[0] = (max(cut[0][0] - context, s0), cut[0][1])
        merged: list[tuple[int, int]] = []
        for start, stop in cut:  # the extended first run may now reach into the next ones
            if merged and start < merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], stop))
            else:
                merged.append((start, stop))
        cut = merged
    runs = tuple(cut)
    short = [r for r in runs if r[1] - r[0] < MIN_SEGMENT]
    runs = tuple(r for r in runs if r[1] - r[0] >= MIN_SEGMENT)
    if short:
        log.info("skipped %d flagged runs shorter than %d samples", len(short), MIN_SEGMENT)
    if not runs:
        raise ParameterError(
            f"Every flagged run is shorter than {MIN_SEGMENT} samples; nothing to diagnose."
        )
    segs = [Segment(ua[s:e], ya[s:e]) for s, e in runs]
    return _diagnose_segments(segs, runs, float(dt), h, a, m, context > 0, runs[0][0])


def diagnose_detection(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    healthy: PhysicalFit,
    result: Any,
    **kwargs: Any,
) -> Diagnosis | None:
    """Diagnose the windows that a :class:`~valvewatch.detection.DetectionResult` flags.

    ``result.energies.start``/``end`` and ``result.faulty`` select the windows and
    ``result.segments`` the contiguous stretches; the other keyword arguments are those of
    :func:`diagnose_record` (``context=result.window`` fits the onset). Returns None when no window
    is faulty.
    """
    try:
        start = np.asarray(result.energies.start)
        end = np.asarray(result.energies.end)
        faulty = np.asarray(result.faulty, dtype=bool)
    except AttributeError:
        raise ParameterError(
            "The 'result' argument must be a DetectionResult (with energies and faulty). "
            f"Got {type(result).__name__}."
        ) from None
    windows = [(int(a), int(b)) for a, b, f in zip(start, end, faulty, strict=True) if f]
    kwargs.setdefault("segments", getattr(result, "segments", None))
    return diagnose_record(u, y, dt, healthy, windows, **kwargs)
