"""Two diagnoses of one record joined: the fault's first stretch and its latest one.

A long faulty record is diagnosed at both ends (:func:`join_diagnoses`): the first flagged
windows, where the fault began (the onset is fitted there, which tells an input offset
from a sensor bias), and the latest ones, which say how big the fault is *now*. A fault
that grew and then stayed (a ramp that ended) looks like neither a constant fault nor one
ramp over the whole record, so the two stretches are fitted apart: each hypothesis keeps
its own size in each, and their information criteria add (the stretches' residuals are
independent), so a kind is ranked by what both show. The joined hypothesis reports the
late stretch's size, interval, mode and rate (the fault as it is now) and the early
stretch's onset; "unknown fault" is the late stretch's test.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._result import Diagnosis, Hypothesis

__all__ = ["join_diagnoses"]


def join_diagnoses(early: Diagnosis, late: Diagnosis) -> Diagnosis:
    """One diagnosis of two disjoint stretches of a record, ``early`` before ``late``.

    Parameters
    ----------
    early, late : Diagnosis
        Diagnoses of the record's first and latest flagged stretches (sample ranges in
        the same record; every sample of ``early`` before every sample of ``late``).

    Returns
    -------
    Diagnosis
        The kinds both diagnoses fitted, ranked by the sum of their two scores, with
        probabilities from those sums; sizes, intervals, modes and rates of ``late``,
        onsets of ``early``; the predictions and segments of both, in record order.
    """
    first = {h.fault: h for h in early.hypotheses}
    both = [(h, first[h.fault]) for h in late.hypotheses if h.fault in first]
    scores = np.array([a.score + b.score for a, b in both])
    w = np.exp(-(scores - scores.min()) / 2.0)
    p = w / w.sum()
    joined = [
        _joined(h_late, h_early, float(s), float(q))
        for (h_late, h_early), s, q in zip(both, scores, p, strict=True)
    ]
    joined.sort(key=lambda h: h.score)
    return replace(
        late,
        hypotheses=tuple(joined),
        n_samples=early.n_samples + late.n_samples,
        n_effective=early.n_effective + late.n_effective,
        segments=early.segments + late.segments,
    )


def _joined(late: Hypothesis, early: Hypothesis, score: float, probability: float) -> Hypothesis:
    return replace(
        late,
        score=score,
        probability=probability,
        onset=early.onset,
        prediction=np.concatenate([early.prediction, late.prediction]),
    )
