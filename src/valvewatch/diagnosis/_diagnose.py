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
is 0 for the healthy model and 1 for a fault (one more for a fitted onset, one more for a
ramp), and ``n_eff`` is one number for all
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

Ramps
-----
With ``ramps=True`` (the default) every fault kind also has a ramp version whose size is
linear in time from the first diagnosed sample to the last (two parameters, the size at
either end; reported: the size now and the rate per hour), fitted from the constant fit
(:mod:`~valvewatch.diagnosis._ramp`). Per kind the version with the lower BIC is kept,
the ramp charged one parameter more than the constant version (also when onsets are
fitted, where its start is not fitted); the kinds are ranked by the kept versions.

Unknown fault
-------------
The best hypothesis's residual energy per sample is compared with the healthy valve's
(``PhysicalFit.residual_rms``): ``R = (RSS_best / n) / rms_healthy^2``. Under a correct
hypothesis ``R`` is a ratio of two variance estimates, F-distributed with
``(n_eff, n_eff_healthy)`` degrees of freedom. The diagnosis is "unknown fault" when
``R`` exceeds both the F distribution's ``1 - alpha`` quantile (``alpha`` = 0.001) and
``min_ratio`` (1.25, which absorbs the small error of the healthy parameters).

The code
--------
This module checks the arguments and chooses the samples diagnosed; one hypothesis is
fitted in :mod:`~valvewatch.diagnosis._fitting`, all of them are ranked and tested in
:mod:`~valvewatch.diagnosis._ranking`, and the result types (:class:`Hypothesis`,
:class:`Diagnosis` and its text) are in :mod:`~valvewatch.diagnosis._result`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._errors import ParameterError
from ._forward import Segment, check_record
from ._identify import PhysicalFit, check_input_range
from ._ranking import diagnose_segments
from ._result import Diagnosis, Hypothesis

__all__ = [
    "Diagnosis",
    "Hypothesis",
    "diagnose",
    "diagnose_detection",
    "diagnose_record",
    "merge_windows",
]

log = logging.getLogger(__name__)

MIN_SEGMENT = 20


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
    ramps: bool = True,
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
    ramps : bool
        True (default): each fault may also be a ramp, its size changing linearly in time
        (see "Ramps" in the module notes); False: faults of constant size only.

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
    return diagnose_segments(
        [Segment(ua, ya)], ((0, ua.size),), float(dt), h, a, m, bool(onset), 0, bool(ramps)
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


def _cut_at_segments(
    runs: tuple[tuple[int, int], ...], segs: tuple[tuple[int, int], ...], context: int
) -> list[tuple[int, int]]:
    """The runs cut where a segment ends, the first extended by ``context`` samples back."""
    cut = [(max(a, s0), min(b, s1)) for a, b in runs for s0, s1 in segs if a < s1 and s0 < b]
    if not cut or not context:
        return cut
    s0 = next(s for s, e in segs if s <= cut[0][0] < e)
    cut[0] = (max(cut[0][0] - context, s0), cut[0][1])
    merged: list[tuple[int, int]] = []
    for a, b in cut:  # the extended first run may now reach into the next ones
        if merged and a < merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def _long_runs(runs: Sequence[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    """The runs of at least ``MIN_SEGMENT`` samples (an error when there are none)."""
    short = [r for r in runs if r[1] - r[0] < MIN_SEGMENT]
    long = tuple(r for r in runs if r[1] - r[0] >= MIN_SEGMENT)
    if short:
        log.info("skipped %d flagged runs shorter than %d samples", len(short), MIN_SEGMENT)
    if not long:
        raise ParameterError(
            f"Every flagged run is shorter than {MIN_SEGMENT} samples; nothing to diagnose."
        )
    return long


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
    ramps: bool = True,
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
    ramps : bool
        As in :func:`diagnose`.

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
    cut = _cut_at_segments(runs, _check_segments(segments, ua.size), context)
    if not cut:
        return None
    runs = _long_runs(cut)
    segs = [Segment(ua[s:e], ya[s:e]) for s, e in runs]
    return diagnose_segments(segs, runs, float(dt), h, a, m, context > 0, runs[0][0], bool(ramps))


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
