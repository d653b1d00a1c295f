"""Choosing the combined verdict's thresholds on labelled records (and scoring the choice).

:func:`tune_thresholds` searches a grid of ``(T_E, T_R2)`` for the balanced accuracy of
the combined verdict over labelled checks ("cannot tell" counts as not stiction); of the
pairs that reach the best, it takes the median of each (the middle of the plateau, away
from its edges). :func:`leave_one_loop_out` scores that procedure honestly: each loop's
records are judged with the thresholds tuned on the other loops only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._check import LoopCheck
from ._result import STICTION
from ._verdict import Thresholds, combine

__all__ = ["balanced_accuracy", "leave_one_loop_out", "tune_thresholds", "verdicts_with"]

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


def tune_thresholds(checks: Sequence[LoopCheck], labels: Sequence[bool]) -> Thresholds:
    """The thresholds that best separate the labelled checks (see the module's notes)."""
    best, plateau = -1.0, []
    for te in EXPLAINED_GRID:
        for tr in R2_GRID:
            called = [v == STICTION for v in verdicts_with(checks, Thresholds(te, tr))]
            score = balanced_accuracy(called, labels)
            if score > best + 1e-12:
                best, plateau = score, [(te, tr)]
            elif abs(score - best) <= 1e-12:
                plateau.append((te, tr))
    te = float(np.median([p[0] for p in plateau]))
    tr = float(np.median([p[1] for p in plateau]))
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
