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
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray
from scipy.special import fdtri  # the F quantile (scipy.stats' f.ppf calls it) without scipy.stats

from ._fitting import HypothesisFit, candidate_onsets, fit_hypothesis
from ._forward import Segment, predict_segments
from ._hypotheses import HYPOTHESES, HypothesisKind, hypothesis_unit, offset_words
from ._identify import Z95, PhysicalFit, effective_samples
from ._ramp import RampFit, fit_ramp, ramp_kinds, ramp_rate, ramp_sentence, rate_unit
from ._result import Diagnosis, Hypothesis

__all__ = ["bic_scores", "diagnose_segments"]

log = logging.getLogger(__name__)

Array = NDArray[np.float64]


def bic_scores(
    fits: Sequence[tuple[HypothesisKind, HypothesisFit]],
    n: int,
    onset: bool,
    extra: Sequence[int] | None = None,
) -> tuple[Array, Array, float]:
    """BIC, BIC weights and the common effective sample size of fitted hypotheses.

    Parameters
    ----------
    fits : sequence of (HypothesisKind, HypothesisFit)
    n : int
        Samples diagnosed.
    onset : bool
        Whether each fault's onset was fitted (one more parameter per fault).
    extra : sequence of int, optional
        Parameters of each fit beyond its kind's (1 for a ramp's rate).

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
    if extra is not None:
        n_par = n_par + np.asarray(extra)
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
        unit=hypothesis_unit(kind, healthy),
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


def _ramp_hypothesis(
    kind: HypothesisKind,
    ramp: RampFit,
    score: float,
    probability: float,
    healthy: PhysicalFit,
    y_all: Array,
    onset: int,
    dt: float,
) -> Hypothesis:
    """The result of a ramp: its size now, its rate per hour, their 95 % intervals."""
    h = _hypothesis(kind, ramp.as_fit(), score, probability, healthy, y_all, onset)
    rate, rate_interval = ramp_rate(kind, healthy, ramp, dt)
    assert h.size is not None
    sentence = ramp_sentence(kind, h.size, rate)
    if h.unit != kind.unit:  # an offset of an input in another unit than kPa
        sentence = sentence.replace("input pressure offset", offset_words(healthy))
        sentence = sentence.replace(" kPa", f" {h.unit}")
    return replace(
        h,
        sentence=sentence,
        mode="ramp",
        rate=rate,
        rate_interval=rate_interval,
        rate_unit=rate_unit(kind) if h.unit == kind.unit else f"{h.unit}/h",
    )


def _fit_ramps(
    fits: Sequence[tuple[HypothesisKind, HypothesisFit]],
    healthy: PhysicalFit,
    segs: list[Segment],
    bounds: tuple[tuple[int, int], ...],
    y_all: Array,
    dt: float,
) -> dict[str, RampFit]:
    """The ramp version of every fault hypothesis, from its constant fit."""
    starts = [a - bounds[0][0] for a, _ in bounds]
    return {
        k.kind: fit_ramp(k, healthy, segs, starts, y_all, dt, f)
        for k, f in fits
        if k.kind in ramp_kinds()
    }


def _choose_modes(
    fits: Sequence[tuple[HypothesisKind, HypothesisFit]],
    ramps: dict[str, RampFit],
    n: int,
    onset: bool,
) -> tuple[list[tuple[HypothesisKind, HypothesisFit, RampFit | None]], Array, Array, float]:
    """Per kind the constant or the ramp version, whichever has the lower BIC (the ramp
    counts one parameter more); the scores and BIC weights of the chosen ones."""
    names = list(ramps)
    by_kind = {k.kind: k for k, _ in fits}
    every = [*fits, *((by_kind[m], ramps[m].as_fit()) for m in names)]
    extra = [0] * len(fits) + [1] * len(names)
    bic_all, _, n_eff = bic_scores(every, n, onset, extra)
    chosen: list[tuple[HypothesisKind, HypothesisFit, RampFit | None]] = []
    scores = []
    for i, (k, f) in enumerate(fits):
        j = len(fits) + names.index(k.kind) if k.kind in ramps else -1
        if j >= 0 and bic_all[j] < bic_all[i]:
            chosen.append((k, f, ramps[k.kind]))
            scores.append(bic_all[j])
        else:
            chosen.append((k, f, None))
            scores.append(bic_all[i])
    bic = np.asarray(scores)
    w = np.exp(-(bic - bic.min()) / 2)
    return chosen, bic, w / w.sum(), n_eff


def diagnose_segments(
    segs: list[Segment],
    bounds: tuple[tuple[int, int], ...],
    dt: float,
    healthy: PhysicalFit,
    alpha: float,
    min_ratio: float,
    onset: bool,
    offset: int,
    ramps: bool = True,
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
    ramps : bool
        Whether to fit the ramp version of each fault too and keep it where the BIC
        prefers it.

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
    ramp_fits = _fit_ramps(fits, healthy, segs, bounds, y_all, dt) if ramps else {}
    chosen, bic, prob, n_eff = _choose_modes(fits, ramp_fits, n, onset)
    hyps = [
        _hypothesis(
            k, f, s, p, healthy, y_all, (offset + f.onset) if onset and k.n_params > 0 else None
        )
        if rf is None
        else _ramp_hypothesis(k, rf, s, p, healthy, y_all, offset, dt)
        for (k, f, rf), s, p in zip(chosen, bic, prob, strict=True)
    ]
    hyps.sort(key=lambda h: h.score)
    ratio = (hyps[0].residual_rms / healthy.residual_rms) ** 2
    bound = max(float(fdtri(n_eff, healthy.n_effective, 1 - alpha)), min_ratio)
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
