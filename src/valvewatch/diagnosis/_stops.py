"""Windows where a record reaches a travel stop: what tells a sensor bias from an input offset.

Once present, an input offset ``o`` and a position-sensor bias ``b = o`` are the same model
wherever the stem stays off its travel limits (the valve sees only the demand minus the
position). At a stop they differ: an offset changes the demand at which the stem reaches the
stop (with a negative offset it may never reach it) and the reading there is the stop, while
a biased transmitter reads the stop plus its bias. A fault present from the first sample has
no onset to tell them apart either, so the stops are all the record has.

The flagged windows of a routine record seldom include a stop (the valve spends little time
there). :func:`travel_stop_windows` finds the stretches in which the healthy valve, driven by
the record's input, rests at a stop, and gives windows around them for the diagnosis to add
to the flagged ones (``diagnose_record(u, y, dt, fit, flagged + stops, ...)``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._errors import ParameterError
from ._forward import Segment, check_record, predict_segments
from ._identify import PhysicalFit

__all__ = ["travel_stop_windows"]


def travel_stop_windows(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    healthy: PhysicalFit,
    *,
    window: int = 160,
    min_samples: int = 3,
    max_windows: int = 10,
    segments: Sequence[tuple[int, int]] | None = None,
) -> list[tuple[int, int]]:
    """Windows of ``window`` samples around the stretches where the healthy stem is at a stop.

    Parameters
    ----------
    u, y : array_like of shape (n,)
        Normalised input and measured position.
    dt : float
        Sample time, s.
    healthy : PhysicalFit
        The healthy valve, driven by ``u`` from the measured start of each segment.
    window : int
        Length of each window, samples; each starts half a window before its stretch (within
        the segment).
    min_samples : int
        Shortest stretch at a stop, samples.
    max_windows : int
        At most this many windows, the longest stretches first (then in time order).
    segments : sequence of (start, stop), optional
        Contiguous stretches of the record.

    Returns
    -------
    list of (start, stop)
        Sample ranges, sorted; empty when the healthy stem never rests at a stop.
    """
    ua, ya = check_record(u, y, dt, min_samples=2)
    if not (isinstance(window, int) and window >= 2 and isinstance(max_windows, int)):
        raise ParameterError(f"The 'window' must be an integer >= 2. Got {window!r}.")
    segs = [(0, ua.size)] if segments is None else [(int(a), int(b)) for a, b in segments]
    found: list[tuple[int, int, int]] = []  # (length, start, stop) of windows
    for a, b in segs:
        pred = predict_segments([Segment(ua[a:b], ya[a:b])], [healthy.candidate()], dt)[0][0]
        at = (pred <= 0.0) | (pred >= 1.0)
        e = np.diff(np.r_[0, at.astype(np.int8), 0])
        for s0, t0 in zip(np.flatnonzero(e == 1), np.flatnonzero(e == -1), strict=True):
            s, t = int(s0), int(t0)
            if t - s < min_samples:
                continue
            start = max(0, min(s - window // 2, b - a - window))
            found.append((t - s, a + start, a + min(start + window, b - a)))
    best = sorted(found, key=lambda f: (-f[0], f[1]))[:max_windows]
    return sorted((s, t) for _, s, t in best)
