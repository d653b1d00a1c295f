"""When a fault began, estimated from the window scores before the alarm was raised (pure).

The alarm is raised some windows after the fault begins (the on-delay, and a fault that
grows). :func:`estimate_onset` walks back from the raising window through the run of
windows whose score stands out of the healthy level: above half-way from the healthy
windows' median score to the rule's threshold. The run must be contiguous in time (a
gap ends it). The estimate is the **end** of the run's first window: the first time by
which the windows' data show the fault. It is never before the first window whose data
could show it, and never before the fault began when that window holds the fault; the
fault began at most one window earlier (tested on simulated faults with a known start).
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from typing import NamedTuple

__all__ = ["ScoredWindow", "estimate_onset"]


class ScoredWindow(NamedTuple):
    """One judged window as the onset estimate needs it (times in Unix s)."""

    start: float
    end: float
    score: float
    faulty: bool


def estimate_onset(windows: Sequence[ScoredWindow], threshold: float) -> float | None:
    """The estimated onset (Unix s) of the fault whose alarm the last window raised.

    Parameters
    ----------
    windows : sequence of ScoredWindow
        The valve's recent windows, oldest first; the last one raised the alarm.
    threshold : float
        The decision rule's threshold on the score.

    Returns
    -------
    float or None
        The end time of the first window of the run (see the module notes); None
        without windows.

    Examples
    --------
    >>> w = [ScoredWindow(16.0 * i, 16.0 * (i + 1), s, s > 1.0)
    ...      for i, s in enumerate([0.1, 0.2, 0.1, 0.7, 1.5, 2.0])]
    >>> estimate_onset(w, 1.0)
    64.0
    """
    if not windows:
        return None
    healthy = [w.score for w in windows if not w.faulty]
    base = statistics.median(healthy) if healthy else min(w.score for w in windows)
    level = base + 0.5 * (threshold - base) if base < threshold else threshold
    i = len(windows) - 1
    while i > 0:
        prev, cur = windows[i - 1], windows[i]
        length = cur.end - cur.start
        if prev.score <= level or cur.start - prev.end > 0.5 * length:
            break
        i -= 1
    return windows[i].end
