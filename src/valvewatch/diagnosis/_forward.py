"""The measured position predicted by the paper's valve with offsets, sensor bias and gain.

Everything here is a thin layer over :func:`valvewatch.valve.simulate`: a hypothesis
changes the :class:`~valvewatch.valve.ValveParams` (``dataclasses.replace``), shifts the
input by an offset, and maps the true stem position to the measured one through a
position transmitter with a bias and a gain::

    y_measured = gain * simulate(u + offset, params, y0=y_true_start) + bias

The model's only state is the stem position, so a segment taken from the middle of a
record needs nothing but its start position. That is estimated, not taken from one noisy
sample: a first simulation starts from ``clip((y[0] - bias) / gain, 0, 1)``; if the
simulated stem stays at rest for the first ``k > 1`` samples (friction holds it), the
start becomes the mean of the measured positions over those ``k`` samples (mapped through
bias and gain), the least-squares estimate of a position at rest, and the segment is
simulated again. With a large friction a stem can stay at rest for hundreds of samples,
and one sample's noise would otherwise persist as an offset over all of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ..valve import ValveParams, simulate

__all__ = [
    "Candidate",
    "Segment",
    "check_record",
    "predict_segments",
    "predict_with_onset",
    "stretches_of",
]

Array = NDArray[np.float64]
#: Stretches of a record shorter than this are left out of a fit.
MIN_STRETCH = 20


@dataclass(frozen=True)
class Candidate:
    """One fully specified valve and transmitter.

    Attributes
    ----------
    params : ValveParams
        Stroke time, time constant and friction of the valve.
    offset : float
        Input offset added to the normalised input, fraction of the input span.
    bias : float
        Position-sensor bias, fraction of stroke.
    gain : float
        Position-sensor gain (1: exact).
    """

    params: ValveParams
    offset: float = 0.0
    bias: float = 0.0
    gain: float = 1.0


@dataclass(frozen=True, eq=False)
class Segment:
    """A contiguous stretch of a record: normalised input and measured position."""

    u: Array
    y: Array

    @property
    def n(self) -> int:
        return int(self.u.size)


def check_record(u: object, y: object, dt: object, *, min_samples: int) -> tuple[Array, Array]:
    """Validate a pair of signals and the sample time; return them as float arrays."""
    if not (isinstance(dt, int | float) and not isinstance(dt, bool) and np.isfinite(dt)):
        raise ParameterError(
            f"The 'dt' parameter must be a positive number of seconds. Got {dt!r}."
        )
    if dt <= 0:
        raise ParameterError(
            f"The 'dt' parameter must be a positive number of seconds. Got {dt!r}."
        )
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim != 1 or ya.shape != ua.shape:
        raise ParameterError(
            f"The 'u' and 'y' arguments must be 1-D of one length. Got {ua.shape} and {ya.shape}."
        )
    if ua.size < min_samples:
        raise ParameterError(
            f"The 'u' and 'y' arguments must have at least {min_samples} samples. Got {ua.size}."
        )
    for name, a in (("u", ua), ("y", ya)):
        if not np.all(np.isfinite(a)):
            bad = int(np.argmax(~np.isfinite(a)))
            raise ParameterError(
                f"The '{name}' argument contains NaN or infinite values (first at sample {bad})."
            )
    return ua, ya


def stretches_of(u: Array, y: Array, segments: object, *, min_samples: int) -> list[Segment]:
    """The record's contiguous stretches of at least ``MIN_STRETCH`` samples.

    Raises
    ------
    ParameterError
        If ``segments`` is not increasing, non-overlapping ranges inside the record, or
        the stretches kept hold fewer than ``min_samples`` samples.
    """
    if segments is None:
        return [Segment(u, y)]
    out: list[Segment] = []
    last = 0
    try:
        bounds = [(int(a), int(b)) for a, b in segments]  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ParameterError(
            f"The 'segments' parameter must be a sequence of (start, stop). Got {segments!r}."
        ) from None
    for a, b in bounds:
        if not (last <= a < b <= u.size):
            raise ParameterError(
                "The 'segments' must be increasing, non-overlapping ranges inside "
                f"0..{u.size}. Got ({a}, {b})."
            )
        last = b
        if b - a >= MIN_STRETCH:
            out.append(Segment(u[a:b], y[a:b]))
    n = sum(s.n for s in out)
    if n < min_samples:
        raise ParameterError(
            f"The record's stretches of at least {MIN_STRETCH} samples hold {n} samples; "
            f"identifying the valve needs at least {min_samples}."
        )
    return out


def predict_segments(
    segments: Sequence[Segment], candidates: Sequence[Candidate], dt: float
) -> list[Array]:
    """Measured position predicted by each candidate on every segment.

    Parameters
    ----------
    segments : sequence of Segment
        The stretches of record to predict, each started from its first measured sample.
    candidates : sequence of Candidate
        Valves to simulate; all are simulated in one batched call per segment.
    dt : float
        Sample time, s.

    Returns
    -------
    list of ndarray of shape (n_candidates, n_samples_of_segment)
        One array per segment.
    """
    nc = len(candidates)
    params = [c.params for c in candidates]
    off = np.array([c.offset for c in candidates])[:, None]
    bias = np.array([c.bias for c in candidates])
    gain = np.array([c.gain for c in candidates])
    out = []
    for seg in segments:
        y0 = np.clip((seg.y[0] - bias) / gain, 0.0, 1.0)
        ub = np.broadcast_to(seg.u, (nc, seg.n)) + off
        yt = simulate(ub, params, dt=dt, y0=y0)
        k = _first_move(yt)
        rest = k > 1
        if np.any(rest):
            mean = np.cumsum(seg.y)[k - 1] / k
            y0 = np.where(rest, np.clip((mean - bias) / gain, 0.0, 1.0), y0)
            yt = simulate(ub, params, dt=dt, y0=y0, out=yt)  # the first run is done with
        del ub
        yt *= gain[:, None]  # in place: a long record's prediction is not copied twice
        yt += bias[:, None]
        out.append(yt)
    return out


def _first_move(yt: Array) -> NDArray[np.int64]:
    """Per row, the first sample that differs from the row's first (the row's length
    when none does), looked for in chunks of a long row rather than with a mask of it."""
    nc, n = yt.shape
    k = np.full(nc, n, dtype=np.int64)
    for a in range(0, n, _MOVE_CHUNK):
        todo = k == n
        if not todo.any():
            break
        moved = yt[todo, a : a + _MOVE_CHUNK] != yt[todo, :1]
        hit = moved.any(axis=1)
        k[np.flatnonzero(todo)[hit]] = a + np.argmax(moved[hit], axis=1)
    return k


#: Samples of a row looked at a time by :func:`_first_move`.
_MOVE_CHUNK = 1 << 16


def predict_with_onset(
    segment: Segment,
    before: Candidate,
    candidates: Sequence[Candidate],
    onset: int,
    dt: float,
    *,
    before_prediction: Array | None = None,
) -> Array:
    """Measured position when the valve is ``before`` until sample ``onset``, then a candidate.

    The healthy valve ``before`` runs from the segment's start (estimated as in
    :func:`predict_segments`) to sample ``onset``; each candidate continues from the true
    stem position reached there. Its changed parameters act on the steps from sample
    ``onset`` on, its sensor bias and gain on the measured samples from ``onset`` on.
    ``before_prediction``, the prediction of ``before`` over the whole segment, may be
    given to save simulating it again.

    Returns
    -------
    ndarray of shape (n_candidates, n_samples)
    """
    if onset <= 0:
        return predict_segments([segment], candidates, dt)[0]
    k0 = min(int(onset), segment.n - 1)
    if before_prediction is None:
        before_prediction = predict_segments([segment], [before], dt)[0][0]
    prefix = before_prediction[: k0 + 1]
    y_true = float(np.clip((prefix[-1] - before.bias) / before.gain, 0.0, 1.0))
    nc = len(candidates)
    params = [c.params for c in candidates]
    off = np.array([c.offset for c in candidates])[:, None]
    bias = np.array([c.bias for c in candidates])[:, None]
    gain = np.array([c.gain for c in candidates])[:, None]
    ub = np.broadcast_to(segment.u[k0:], (nc, segment.n - k0)) + off
    yt = simulate(ub, params, dt=dt, y0=np.full(nc, y_true))
    out = np.empty((nc, segment.n))
    out[:, :k0] = prefix[:k0]
    out[:, k0:] = gain * yt + bias
    return out
