"""Signal problems of a recorded position: spikes and frozen stretches.

Neither is a fault of the valve: a spike is one reading far from its neighbours (a
transmission glitch), a frozen stretch a run of identical readings where the record's own
noise makes such a run improbable (a stale historian tag). Both are found from the record
alone, optionally with a prediction of the healthy position (which tells a fast stroke from
a spike), and reported as masks; the detector leaves the masked samples out of its window
energies and calls a window with too many of them a "signal problem".

**Spikes.** A sample is a spike when it stands further than ``spike_sigmas`` robust
standard deviations (and at least ``min_spike`` of stroke) from the median of the 7 samples
around it, both in the reading ``y`` and, when a prediction is given, in the residual
``y - yhat``. The robust standard deviation is ``1.4826 MAD`` of those deviations over the
record, at least half the reading's quantisation step. Up to three adjacent spiked samples
are found. A step of the reading is not a spike (the median follows it), nor is a stroke the
prediction misses by a sample (at coarse sampling): the reading itself has no excursion
there.

**Frozen stretches.** Let ``p`` be the share of consecutive readings that are identical
where the valve rests (where the prediction does not move; everywhere without one),
estimated at the run's own reading level from the rest of the record (a quantised reading
repeats more at the middle of its step), and at least the record's overall share. A run
of ``L`` identical readings then has the chance ``p^(L-1)`` of happening by itself; the run is
called frozen when that chance, times the number of samples, is below ``false_rate`` and the
run is at least ``min_frozen`` samples long. A record whose readings repeat most of the time
(``p >= max_repeat``: a transmitter without visible noise) gets no frozen stretches: a stuck
valve and a stale tag look the same there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError

__all__ = ["SignalProblems", "find_signal_problems"]

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


@dataclass(frozen=True)
class SignalProblems:
    """Where a recorded position has spikes and frozen stretches.

    Attributes
    ----------
    spikes, frozen : ndarray of bool
        Masks over the record's samples.
    repeat_probability : float
        Share of identical consecutive readings where the valve rests (``p``).
    frozen_min_samples : int or None
        The shortest length from which a run of identical readings was frozen at its level
        (None: no run was long enough to be looked at, or none is looked for).
    spike_threshold : float
        Deviation from the local median above which a reading is a spike, fraction of stroke.
    """

    spikes: Mask
    frozen: Mask
    repeat_probability: float
    frozen_min_samples: int | None
    spike_threshold: float

    @property
    def mask(self) -> Mask:
        """Samples to leave out: spikes or frozen."""
        return self.spikes | self.frozen

    def summary(self) -> dict[str, object]:
        """Counts, for reports: spikes, frozen samples and stretches, the rules' numbers."""
        edges = np.diff(np.r_[0, self.frozen.astype(np.int8), 0])
        return {
            "spikes": int(self.spikes.sum()),
            "frozen_samples": int(self.frozen.sum()),
            "frozen_stretches": int((edges == 1).sum()),
            "repeat_probability": self.repeat_probability,
            "frozen_min_samples": self.frozen_min_samples,
            "spike_threshold": self.spike_threshold,
        }


#: Samples whose 7-sample medians are taken at once: ``np.median`` copies the windows
#: (7 values a sample), which for a long record would be 56 bytes a sample.
_MEDIAN_CHUNK = 1 << 16


def _median7(r: Array) -> Array:
    pad = np.pad(r, 3, mode="edge")
    view = np.lib.stride_tricks.sliding_window_view(pad, 7)
    out = np.empty(r.size)
    for a in range(0, r.size, _MEDIAN_CHUNK):  # each median is one of its row's values
        out[a : a + _MEDIAN_CHUNK] = np.median(view[a : a + _MEDIAN_CHUNK], axis=1)
    return out


def _quantum(y: Array) -> float:
    """The reading's grid step, if it has one (the smallest change, when most changes are
    multiples of it), else 0."""
    d = np.abs(np.diff(y))
    d = d[d > 1e-12]
    if d.size < 10:
        return 0.0
    q = float(np.min(d))
    ratio = d / q
    on_grid = np.abs(ratio - np.round(ratio)) < 1e-6
    return q if on_grid.mean() > 0.9 else 0.0


def _runs(equal: Mask) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Start and stop (sample indices) of each run of identical readings (>= 2 samples)."""
    e = np.diff(np.r_[0, equal.astype(np.int8), 0])
    starts = np.flatnonzero(e == 1)
    stops = np.flatnonzero(e == -1) + 1
    return starts, stops


def find_signal_problems(
    y: ArrayLike,
    yhat: ArrayLike | None = None,
    *,
    spike_sigmas: float = 8.0,
    min_spike: float = 0.005,
    false_rate: float = 1e-3,
    min_frozen: int = 5,
    max_repeat: float = 0.9,
) -> SignalProblems:
    """Find spikes and frozen stretches in a recorded position (see the module notes).

    Parameters
    ----------
    y : array_like of shape (n,)
        Recorded position, fraction of stroke.
    yhat : array_like of shape (n,), optional
        A prediction of the healthy position from the input (the physical model's).
    spike_sigmas, min_spike : float
        A spike stands further than ``spike_sigmas`` robust standard deviations, and at
        least ``min_spike`` of stroke, from its local median.
    false_rate : float
        Chance, per record, of calling a run of noise frozen.
    min_frozen : int
        Shortest frozen stretch, samples.
    max_repeat : float
        Above this share of repeated readings no frozen stretch is looked for.

    Examples
    --------
    >>> y = np.random.default_rng(0).normal(0.5, 0.002, 1000)
    >>> y[100] += 0.05
    >>> y[500:540] = y[500]
    >>> p = find_signal_problems(y)
    >>> np.flatnonzero(p.spikes).tolist(), int(p.frozen.sum())
    ([100], 40)
    """
    ya = np.asarray(y, dtype=np.float64)
    if ya.ndim != 1 or ya.size < 8 or not np.all(np.isfinite(ya)):
        raise ParameterError(
            f"The 'y' argument must be 1-D, finite, with at least 8 samples. Got shape {ya.shape}."
        )
    pred = None if yhat is None else np.asarray(yhat, dtype=np.float64)
    if pred is not None and pred.shape != ya.shape:
        raise ParameterError(f"The 'yhat' argument must have the shape of 'y' {ya.shape}.")
    q = _quantum(ya)
    spikes, thr = _outliers(ya, q, spike_sigmas, min_spike)
    if pred is not None:
        in_residual, thr = _outliers(ya - pred, q, spike_sigmas, min_spike)
        spikes &= in_residual
    frozen, p, length = _frozen(ya, pred, spikes, false_rate, min_frozen, max_repeat)
    return SignalProblems(spikes & ~frozen, frozen, p, length, thr)


def _outliers(r: Array, q: float, sigmas: float, least: float) -> tuple[NDArray[np.bool_], float]:
    """Samples further than ``sigmas`` robust deviations (and ``least``) from their local
    median, and that distance."""
    dev = r - _median7(r)
    scale = max(1.4826 * float(np.median(np.abs(dev))), 0.5 * q, 1e-6)
    thr = max(sigmas * scale, least)
    return np.abs(dev) > thr, thr


def _frozen(
    y: Array, pred: Array | None, spikes: Mask, false_rate: float, min_frozen: int,
    max_repeat: float,
) -> tuple[Mask, float, int | None]:  # fmt: skip
    """Runs of identical readings too long for the record's own repeat rate at their level.

    The rate is estimated per reading level (a quantised reading repeats more at the middle
    of its step than at its edges), without the run itself; a level seen nowhere else takes
    the record's overall rate.
    """
    same = y[1:] == y[:-1]
    rest = np.ones(same.size, bool) if pred is None else pred[1:] == pred[:-1]
    rest &= ~(spikes[1:] | spikes[:-1])
    p = float(same[rest].mean()) if rest.any() else 1.0
    frozen = np.zeros(y.size, bool)
    if p >= max_repeat:
        return frozen, p, None
    levels, inverse = np.unique(y[:-1], return_inverse=True)
    pairs = np.bincount(inverse[rest], minlength=levels.size)
    repeats = np.bincount(inverse[rest & same], minlength=levels.size)
    starts, stops = _runs(same)
    shortest = None
    for a, b in zip(starts, stops, strict=True):
        if b - a < min_frozen:
            continue
        lev = inverse[a]
        own = int(rest[a : b - 1].sum())
        n_other = pairs[lev] - own
        pv = (repeats[lev] - own) / n_other if n_other > 0 else p
        pv = min(max(pv, p), max_repeat)
        if pv > 0:
            length = max(min_frozen, 1 + math.ceil(math.log(false_rate / y.size) / math.log(pv)))
        else:  # the record never repeats a reading at rest: any run is too long
            length = min_frozen
        shortest = length if shortest is None else min(shortest, length)
        if b - a >= length:
            frozen[a:b] = True
    return frozen, p, shortest
