"""Judging windows of routine operating data: only where the data can tell.

A plant's record holds long stretches in which nothing could show a fault: the valve
stands still, the input sits inside the friction band, the historian froze or spiked. This
module gives every window one of the verdicts of DESIGN.md:

``signal problem``
    more than ``max_masked`` of the window's samples are spikes or frozen
    (:func:`~valvewatch.detection.find_signal_problems`);
``outside the trained envelope``
    more than the envelope's share of its samples lie outside the input or position band the
    model was trained on (:class:`~valvewatch.detection.OperatingEnvelope`);
``not enough excitation``
    no fault kind could be seen in it: for every kind, a fault of the target size would
    raise the window's residual energy above its threshold with probability below
    ``min_power`` (computed from the fault's *signature*, the healthy model's prediction with
    the fault minus without it, from the input alone, never from the measured output);
``faulty`` / ``normal``
    the residual energy of the usable samples is above / not above the window's threshold.

**The threshold** of each window is the ``1 - false_alarm_rate`` quantile of the healthy
residual energy over its usable samples (:class:`~valvewatch.detection.WindowNoise`), with
what a healthy valve may add within its declared tolerance (its *tolerance signatures*:
for each tolerated parameter the prediction with the parameter at the edge of its tolerance,
on either side, minus the healthy prediction) bounded by the sum over the parameters of the
larger of the two signatures' norms, times ``threshold_scale`` (>= 1: the factor by which
the healthy training windows' energies exceed the noise model's quantiles, where the
residual has heavier tails than a Gaussian one).

Only ``faulty`` windows count toward alarms; the others are reported apart, with the share
of the record that could show each fault kind.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ._energies import window_bounds
from ._envelope import OperatingEnvelope
from ._window_noise import WindowNoise

__all__ = [
    "FAULTY",
    "NORMAL",
    "NOT_ENOUGH_EXCITATION",
    "OUTSIDE_ENVELOPE",
    "SIGNAL_PROBLEM",
    "VERDICTS",
    "RoutineWindows",
    "judge_windows",
    "segment_windows",
]

NORMAL = "normal"
FAULTY = "faulty"
NOT_ENOUGH_EXCITATION = "not enough excitation"
OUTSIDE_ENVELOPE = "outside the trained envelope"
SIGNAL_PROBLEM = "signal problem"
#: The verdict words, in the order of the summary.
VERDICTS = (NORMAL, FAULTY, NOT_ENOUGH_EXCITATION, OUTSIDE_ENVELOPE, SIGNAL_PROBLEM)

Array = NDArray[np.float64]


def segment_windows(
    n: int, window: int, step: int | None = None, segments: Sequence[tuple[int, int]] | None = None
) -> NDArray[np.int64]:
    """``[start, end)`` of the whole windows of each segment (default: the whole record)."""
    segs = [(0, n)] if segments is None else [(int(a), int(b)) for a, b in segments]
    parts = [window_bounds(b - a, window, step) + a for a, b in segs if b - a >= window]
    return np.concatenate(parts) if parts else np.zeros((0, 2), np.int64)


@dataclass(frozen=True, eq=False)
class RoutineWindows:
    """The verdict of every window, and why.

    Attributes
    ----------
    bounds : ndarray of shape (n_windows, 2)
        ``[start, end)`` sample indices.
    energy, threshold : ndarray
        Residual energy of the usable samples and its healthy threshold.
    usable : ndarray of int
        Samples of the window not masked as signal problems.
    verdict : tuple of str
        One of :data:`VERDICTS` per window.
    power : dict of str to ndarray
        Per fault kind: the (lower bound on the) probability that a fault of the target size
        would make the window faulty.
    can_show : dict of str to ndarray of bool
        Per fault kind: ``power >= min_power`` (whatever the verdict; a detection rate of
        kind X is over the windows judged that can show X).
    false_alarm_rate, min_power : float
        The rate the thresholds are set for, and the power a window must reach.
    """

    bounds: NDArray[np.int64]
    energy: Array
    threshold: Array
    usable: NDArray[np.int64]
    verdict: tuple[str, ...]
    power: dict[str, Array]
    can_show: dict[str, NDArray[np.bool_]]
    false_alarm_rate: float
    min_power: float

    @property
    def faulty(self) -> NDArray[np.bool_]:
        """Whether each window's verdict is faulty."""
        return np.array([v == FAULTY for v in self.verdict], dtype=bool)

    @property
    def judged(self) -> NDArray[np.bool_]:
        """Whether each window was judged (normal or faulty)."""
        return np.array([v in (NORMAL, FAULTY) for v in self.verdict], dtype=bool)

    def summary(self) -> dict[str, Any]:
        """Counts per verdict, the judged share, and per kind the share of windows judged that
        could show it (``can_show_fraction``)."""
        n = len(self.verdict)
        judged = self.judged
        counts = {v: sum(1 for w in self.verdict if w == v) for v in VERDICTS}
        return {
            "windows": n,
            "verdicts": counts,
            "faulty": counts[FAULTY],
            "judged_fraction": (counts[NORMAL] + counts[FAULTY]) / n if n else 0.0,
            "can_show_fraction": {
                k: float((v & judged).mean()) if n else 0.0 for k, v in self.can_show.items()
            },
            "false_alarm_rate": self.false_alarm_rate,
            "min_power": self.min_power,
        }

    def windows(self) -> list[dict[str, Any]]:
        """One dict per window: bounds, energy, threshold, usable samples, verdict, can-show."""
        out = []
        for i, (s, e) in enumerate(self.bounds):
            out.append({
                "start": int(s), "end": int(e), "energy_residual": float(self.energy[i]),
                "threshold": float(self.threshold[i]), "usable_samples": int(self.usable[i]),
                "verdict": self.verdict[i], "faulty": self.verdict[i] == FAULTY,
                "can_show": sorted(k for k, v in self.can_show.items() if v[i]),
            })  # fmt: skip
        return out


def _norms(sig: Array, keep: NDArray[np.bool_], bounds: NDArray[np.int64]) -> Array:
    c = np.empty(sig.size + 1)  # 0, then the running sum of the kept squares
    c[0] = 0.0
    sq = np.multiply(sig, sig, out=c[1:])
    sq[~keep] = 0.0
    np.cumsum(sq, out=sq)
    return np.sqrt(np.maximum(c[bounds[:, 1]] - c[bounds[:, 0]], 0.0))


def _powers(
    sig: Array, keep: NDArray[np.bool_], bounds: NDArray[np.int64], usable: NDArray[np.int64],
    tau: Array, bound: Array, noise: WindowNoise,
) -> Array:  # fmt: skip
    """The power of one signature in every window (0 where no sample is usable)."""
    out = np.zeros(len(bounds))
    for i, (s, e) in enumerate(bounds):
        if usable[i]:
            out[i] = noise.power(float(tau[i]), sig[s:e][keep[s:e]], float(bound[i]))
    return out


def _check(r: ArrayLike, name: str, n: int) -> Array:
    a = np.asarray(r, dtype=np.float64)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"The '{name}' argument must be finite of shape ({n},).")
    return a


def judge_windows(
    residual: ArrayLike,
    signatures: Mapping[str, ArrayLike],
    noise: WindowNoise,
    *,
    tolerance: Mapping[str, Sequence[ArrayLike]] | None = None,
    mask: ArrayLike | None = None,
    envelope: OperatingEnvelope | None = None,
    u: ArrayLike | None = None,
    y: ArrayLike | None = None,
    window: int = 160,
    step: int | None = None,
    segments: Sequence[tuple[int, int]] | None = None,
    false_alarm_rate: float = 0.01,
    min_power: float = 0.9,
    max_masked: float = 0.1,
    threshold_scale: float = 1.0,
) -> RoutineWindows:
    """Give every window of a record its verdict (see the module notes).

    Parameters
    ----------
    residual : array_like of shape (n,)
        Measured minus predicted healthy position, fraction of stroke.
    signatures : mapping of str to array_like of shape (n,)
        Per fault kind, the signature of a fault of the target size. Each is read once
        and reduced to its windows' powers before the next is read, so a mapping that
        computes a signature when it is looked up holds one at a time (a long record's).
    noise : WindowNoise
        The healthy residual's noise model.
    tolerance : mapping of str to sequence of array_like, optional
        Per tolerated parameter, its tolerance signatures (one per side), each likewise
        read once and reduced to its windows' norms.
    mask : array_like of bool, optional
        Samples to leave out (spikes, frozen stretches).
    envelope : OperatingEnvelope, optional
        With ``u`` and ``y`` (normalised input and position): windows outside it are
        "outside the trained envelope".
    window, step, segments
        Windows of ``window`` samples every ``step`` within each segment.
    false_alarm_rate, min_power, max_masked : float
        See the module notes.
    threshold_scale : float
        Factor (>= 1) on every threshold, from a calibration of the noise model on healthy
        windows (a residual with heavier tails than the Gaussian model's).
    """
    r = _check(residual, "residual", np.size(residual))
    n = r.size
    keep = ~(np.zeros(n, bool) if mask is None else np.asarray(mask, dtype=bool).reshape(n))
    if not (0 < false_alarm_rate < 1 and 0 < min_power < 1 and 0 <= max_masked < 1):
        raise ParameterError(
            "The 'false_alarm_rate' and 'min_power' must be in (0, 1) and 'max_masked' in [0, 1)."
        )
    b = segment_windows(n, window, step, segments)
    usable = (np.r_[0, np.cumsum(keep)][b[:, 1]] - np.r_[0, np.cumsum(keep)][b[:, 0]]).astype(
        np.int64
    )
    energy = _norms(r, keep, b) ** 2
    bound = np.zeros(len(b))
    for sides in (tolerance or {}).values():
        bound += np.max([_norms(_check(s, "tolerance", n), keep, b) for s in sides], axis=0)
    if not (threshold_scale >= 1.0 and np.isfinite(threshold_scale)):
        raise ParameterError(f"The 'threshold_scale' must be >= 1. Got {threshold_scale!r}.")
    tau = threshold_scale * noise.thresholds(usable, bound, false_alarm_rate)
    power = {k: _powers(_check(signatures[k], f"signatures[{k!r}]", n), keep, b, usable, tau,
                        bound, noise) for k in signatures}  # fmt: skip
    can = {k: p >= min_power for k, p in power.items()}
    outside = np.zeros(len(b), bool)
    if envelope is not None and u is not None and y is not None:
        outside = envelope.outside(u, y, b)
    verdict = []
    for i in range(len(b)):
        if usable[i] < (1.0 - max_masked) * (b[i, 1] - b[i, 0]):
            verdict.append(SIGNAL_PROBLEM)
        elif outside[i]:
            verdict.append(OUTSIDE_ENVELOPE)
        elif not any(c[i] for c in can.values()):
            verdict.append(NOT_ENOUGH_EXCITATION)
        else:
            verdict.append(FAULTY if energy[i] > tau[i] else NORMAL)
    return RoutineWindows(b, energy, tau, usable, tuple(verdict), power, can,
                          float(false_alarm_rate), float(min_power))  # fmt: skip
