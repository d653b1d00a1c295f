"""Choosing the combined verdict's thresholds on labelled records (and scoring the choice).

:func:`tune_thresholds` computes the balanced accuracy of the combined verdict over
labelled checks ("cannot tell" counts as not stiction) on a grid of ``(T_E, T_R2)`` and
takes the median of each coordinate over the points within half a record's weight of
the best (the middle of the best region, away from its edges and from a lone spike that
one record makes). :func:`leave_one_loop_out` scores that procedure honestly: each loop's
records are judged with the thresholds tuned on the other loops only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ._check import LoopCheck
from ._result import STICTION
from ._verdict import Thresholds, combine

__all__ = [
    "accuracy_landscape",
    "balanced_accuracy",
    "leave_one_loop_out",
    "tune_thresholds",
    "verdicts_with",
]

EXPLAINED_GRID = np.round(np.arange(0.01, 0.305, 0.01), 3)
R2_GRID = np.round(np.arange(0.025, 0.81, 0.025), 3)


def balanced_accuracy(called: Sequence[bool], labels: Sequence[bool]) -> float:
    """Mean of the share of stiction records called stiction and of the others not."""
    c, y = np.asarray(called, bool), np.asarray(labels, bool)
    if not y.any() or y.all():
        return float(np.mean(c == y))
    return 0.5 * (float(np.mean(c[y])) + float(np.mean(~c[~y])))


def verdicts_with(checks: Sequence[LoopCheck], t: Thresholds) -> list[str]:
    """The combined verdict of each check with the thresholds ``t`` (its methods kept)."""
    out = []
    for c in checks:
        if c.signals is None or not c.methods:
            out.append(c.verdict.verdict)
            continue
        out.append(combine(c.signals, {m.name: m for m in c.methods}, c.fit, t).verdict)
    return out


def accuracy_landscape(checks: Sequence[LoopCheck], labels: Sequence[bool]) -> NDArray[np.float64]:
    """The balanced accuracy at every ``(T_E, T_R2)`` of the two grids."""
    out = np.zeros((EXPLAINED_GRID.size, R2_GRID.size))
    for a, te in enumerate(EXPLAINED_GRID):
        for b, tr in enumerate(R2_GRID):
            called = [v == STICTION for v in verdicts_with(checks, Thresholds(te, tr))]
            out[a, b] = balanced_accuracy(called, labels)
    return out


def tune_thresholds(checks: Sequence[LoopCheck], labels: Sequence[bool]) -> Thresholds:
    """The thresholds that best separate the labelled checks (see the module's notes)."""
    y = np.asarray(labels, bool)
    land = accuracy_landscape(checks, labels)
    # half of what one record weighs in the balanced accuracy
    tol = 0.5 * min(0.5 / max(int(y.sum()), 1), 0.5 / max(int((~y).sum()), 1))
    a, b = np.nonzero(land >= land.max() - tol)
    te, tr = float(np.median(EXPLAINED_GRID[a])), float(np.median(R2_GRID[b]))
    return Thresholds(round(te, 4), round(tr, 4))


def leave_one_loop_out(
    checks: Sequence[LoopCheck], labels: Sequence[bool], loops: Sequence[str]
) -> tuple[list[str], dict[str, Thresholds]]:
    """Each record's verdict with thresholds tuned without its loop, and those thresholds."""
    verdicts: list[str] = [""] * len(checks)
    chosen: dict[str, Thresholds] = {}
    for loop in dict.fromkeys(loops):
        inside = [i for i, lp in enumerate(loops) if lp == loop]
        rest = [i for i, lp in enumerate(loops) if lp != loop]
        t = tune_thresholds([checks[i] for i in rest], [labels[i] for i in rest])
        chosen[loop] = t
        for i, v in zip(inside, verdicts_with([checks[i] for i in inside], t), strict=True):
            verdicts[i] = v
    return verdicts, chosen
