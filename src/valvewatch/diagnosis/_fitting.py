"""One fault hypothesis fitted to the segments of a record: its size, uncertainty and onset.

The method (a coarse grid, then a bounded least-squares refinement in the grid cells
around the best point; the onset candidates and how one is chosen) is described under
"The fit" and "Onset" in :mod:`valvewatch.diagnosis._diagnose`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ._forward import Candidate, Segment, predict_segments, predict_with_onset
from ._hypotheses import HypothesisKind
from ._identify import DIFF_STEP, PhysicalFit, effective_samples

__all__ = ["HypothesisFit", "candidate_onsets", "fit_hypothesis"]

Array = NDArray[np.float64]

# Samples back from a candidate onset that are tried too: a valve fault shows only at
# the first motion after its onset.
_BACK_FROM_THRESHOLD = (0, 1, 2, 3, 5, 8, 12, 18, 27, 40, 60, 90, 135, 200)
_BACK_FROM_CHANGE_POINT = (0, 3, 8, 15, 30, 60)


class HypothesisFit(NamedTuple):
    """One hypothesis fitted to the pooled segments.

    Attributes
    ----------
    value : float
        The fitted parameter in its internal scale (NaN for the healthy model).
    residual : ndarray of shape (n_samples,)
        Fitted prediction minus measurement, segments concatenated.
    se : float
        Standard error of ``value`` (NaN for the healthy model, inf when the Jacobian
        vanishes).
    onset : int
        Sample of the first segment at which the fault starts (0: throughout).
    """

    value: float
    residual: Array
    se: float
    onset: int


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


def candidate_onsets(seg: Segment, before_pred: Array, healthy: PhysicalFit) -> list[int]:
    """Candidate onsets of a fault in a segment (see "Onset" in ``_diagnose``).

    Parameters
    ----------
    seg : Segment
        The first segment diagnosed.
    before_pred : ndarray of shape (n_samples,)
        The healthy valve's prediction of its measured position, fraction of stroke.
    healthy : PhysicalFit
        The healthy valve (its ``residual_rms`` sets the thresholds).

    Returns
    -------
    list of int
        Sorted sample indices, always including 0.
    """
    r2 = (seg.y - before_pred) ** 2
    sig = healthy.residual_rms
    a = np.sqrt(r2)
    run = np.convolve(a, np.ones(5) / 5, mode="full")[4 : 4 + a.size]  # mean of a[k:k+5]
    hit = np.flatnonzero((a > 4 * sig) & (run > 3 * sig))
    out = {0}
    if hit.size:
        k = int(hit[0])
        out |= {max(k - j, 0) for j in _BACK_FROM_THRESHOLD}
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
            out |= {max(kc - j, 0) for j in _BACK_FROM_CHANGE_POINT}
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


def _grid_rss(
    segs: Sequence[Segment],
    before: Candidate,
    before_pred: Array,
    cands: Sequence[Candidate],
    onset: int,
    dt: float,
) -> Array:
    """The pooled RSS of each candidate, the fault starting at ``onset``."""
    preds = _predict_all(segs, before, before_pred, cands, onset, dt)
    return np.asarray(sum(np.sum((p - s.y) ** 2, axis=1) for p, s in zip(preds, segs, strict=True)))


def _grid_search(
    segs: Sequence[Segment],
    before: Candidate,
    before_pred: Array,
    cands: Sequence[Candidate],
    onsets: Sequence[int],
    dt: float,
) -> tuple[int, int]:
    """The best grid point and onset: ``(index into cands, onset)``.

    The size fitted as if the fault acted throughout is close to the true size: it picks
    the onset among sizes near it, then all sizes are searched at that onset.
    """

    def rss_at(k0: int, idx: slice) -> Array:
        return _grid_rss(segs, before, before_pred, cands[idx], k0, dt)

    rss0 = rss_at(0, slice(None))
    best = (float(rss0.min()), int(np.argmin(rss0)), 0)
    if len(onsets) > 1:
        j0, j1 = max(best[1] - 3, 0), min(best[1] + 4, len(cands))
        best = (_parabola_min(rss_at(0, slice(j0, j1))), best[1], 0)
        for k0 in onsets[1:]:
            rss = rss_at(k0, slice(j0, j1))
            m = _parabola_min(rss)
            if m < best[0]:
                best = (m, j0 + int(np.argmin(rss)), k0)
        if best[2] > 0:
            rss = rss_at(best[2], slice(None))
            best = (float(rss.min()), int(np.argmin(rss)), best[2])
    return best[1], best[2]


def _refine(
    kind: HypothesisKind,
    healthy: PhysicalFit,
    segs: Sequence[Segment],
    y_all: Array,
    dt: float,
    before_pred: Array,
    grid: Array,
    i: int,
    onset: int,
) -> HypothesisFit:
    """Least squares in the grid cells around ``grid[i]``, and the standard error."""
    lo, hi = kind.bounds(healthy)
    before = healthy.candidate()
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
    return HypothesisFit(float(res.x[0]), r, se, onset)


def fit_hypothesis(
    kind: HypothesisKind,
    healthy: PhysicalFit,
    segs: Sequence[Segment],
    y_all: Array,
    dt: float,
    onsets: Sequence[int],
    before_pred: Array,
) -> HypothesisFit:
    """Fit one hypothesis to the pooled segments.

    Parameters
    ----------
    kind : HypothesisKind
    healthy : PhysicalFit
        The healthy valve the hypothesis starts from.
    segs : sequence of Segment
        The segments diagnosed, each simulated from its own first measured sample.
    y_all : ndarray of shape (n_samples,)
        The segments' measured positions, concatenated (fraction of stroke).
    dt : float
        Sample time, s.
    onsets : sequence of int
        Candidate onsets in the first segment (``[0]``: the fault acts throughout).
    before_pred : ndarray
        The healthy valve's prediction of the first segment.

    Returns
    -------
    HypothesisFit
    """
    before = healthy.candidate()
    if kind.n_params == 0:
        pred = np.concatenate([p[0] for p in predict_segments(segs, [before], dt)])
        return HypothesisFit(math.nan, pred - y_all, math.nan, 0)
    lo, hi = kind.bounds(healthy)
    grid = np.clip(kind.grid(healthy), lo, hi)
    cands = [kind.candidate(healthy, float(x)) for x in grid]
    i, onset = _grid_search(segs, before, before_pred, cands, onsets, dt)
    return _refine(kind, healthy, segs, y_all, dt, before_pred, grid, i, onset)
