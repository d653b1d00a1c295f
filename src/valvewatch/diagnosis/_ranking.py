"""Every hypothesis fitted to the segments, ranked by BIC, and the test of "unknown fault".

The information criterion (BIC with a common effective sample size), the probabilities
(BIC weights) and the test of the best hypothesis's residual against the healthy level
are described under "The ranking" and "Unknown fault" in
:mod:`valvewatch.diagnosis._diagnose`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.stats import f as f_dist

from ._fitting import HypothesisFit, candidate_onsets, fit_hypothesis
from ._forward import Segment, predict_segments
from ._hypotheses import HYPOTHESES, HypothesisKind
from ._identify import Z95, PhysicalFit, effective_samples
from ._result import Diagnosis, Hypothesis

__all__ = ["bic_scores", "diagnose_segments"]

log = logging.getLogger(__name__)

Array = NDArray[np.float64]


def bic_scores(
    fits: Sequence[tuple[HypothesisKind, HypothesisFit]], n: int, onset: bool
) -> tuple[Array, Array, float]:
    """BIC, BIC weights and the common effective sample size of fitted hypotheses.

    Parameters
    ----------
    fits : sequence of (HypothesisKind, HypothesisFit)
    n : int
        Samples diagnosed.
    onset : bool
        Whether each fault's onset was fitted (one more parameter per fault).

    Returns
    -------
    bic, probability : ndarray of shape (n_hypotheses,)
    n_eff : float
        The effective sample size of the residual with the smallest RSS.
    """
    rss = np.array([float(f.residual @ f.residual) for _, f in fits])
    rss = np.maximum(rss, 1e-300)
    ibest = int(np.argmin(rss))
    n_eff = effective_samples(fits[ibest][1].residual)
    n_par = np.array([k.n_params + (onset and k.n_params > 0) for k, _ in fits])
    bic = n_eff * np.log(rss / n) + n_par * math.log(n_eff)
    w = np.exp(-(bic - bic.min()) / 2)
    return bic, w / w.sum(), n_eff


def _hypothesis(
    kind: HypothesisKind,
    fit: HypothesisFit,
    score: float,
    probability: float,
    healthy: PhysicalFit,
    y_all: Array,
    onset: int | None,
) -> Hypothesis:
    """The result of one fitted hypothesis: its size and 95 % interval in its unit."""
    x, r, se = fit.value, fit.residual, fit.se
    if kind.n_params == 0:
        size, interval = None, None
    else:
        lo, hi = kind.bounds(healthy)
        size = kind.size(healthy, x)
        xl = max(x - Z95 * se, lo) if math.isfinite(se) else lo
        xh = min(x + Z95 * se, hi) if math.isfinite(se) else hi
        interval = (kind.size(healthy, xl), kind.size(healthy, xh))
    return Hypothesis(
        fault=kind.kind,
        size=size,
        unit=kind.unit,
        interval=interval,
        baseline=kind.baseline(healthy),
        score=float(score),
        probability=float(probability),
        residual_rms=math.sqrt(float(r @ r) / y_all.size),
        value=x,
        sentence=kind.sentence(healthy, size if size is not None else math.nan),
        prediction=r + y_all,
        onset=onset,
    )


def diagnose_segments(
    segs: list[Segment],
    bounds: tuple[tuple[int, int], ...],
    dt: float,
    healthy: PhysicalFit,
    alpha: float,
    min_ratio: float,
    onset: bool,
    offset: int,
) -> Diagnosis:
    """Fit every hypothesis of :data:`HYPOTHESES` to the pooled segments and rank them.

    Parameters
    ----------
    segs : list of Segment
        The segments diagnosed (already checked).
    bounds : tuple of (start, stop)
        Their sample ranges in the caller's record (reported as ``Diagnosis.segments``).
    dt : float
        Sample time, s.
    healthy : PhysicalFit
    alpha, min_ratio : float
        The "unknown fault" test (checked).
    onset : bool
        Whether to fit each fault's onset in the first segment.
    offset : int
        The first segment's start in the caller's record (added to the fitted onsets).

    Returns
    -------
    Diagnosis
    """
    y_all = np.concatenate([s.y for s in segs])
    n = int(y_all.size)
    before_pred = predict_segments(segs[:1], [healthy.candidate()], dt)[0][0]
    onsets = candidate_onsets(segs[0], before_pred, healthy) if onset else [0]
    fits = [
        (k, fit_hypothesis(k, healthy, segs, y_all, dt, onsets, before_pred)) for k in HYPOTHESES
    ]
    bic, prob, n_eff = bic_scores(fits, n, onset)
    hyps = [
        _hypothesis(
            k, f, s, p, healthy, y_all, (offset + f.onset) if onset and k.n_params > 0 else None
        )
        for (k, f), s, p in zip(fits, bic, prob, strict=True)
    ]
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
