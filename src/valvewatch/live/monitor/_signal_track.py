"""One monitored signal: its samples waiting to be resampled, and the frozen-value watch.

:meth:`SignalTrack.take` resamples the waiting samples onto the monitor's grid exactly as
the file path does (:func:`valvewatch.data._time.resample_one`); samples that are all on
the grid, one per grid point (a historian's or a plant's regular stream), are taken as
they are, which gives the same values without the general resampling's cost.

A signal whose value repeats exactly, with advancing source time stamps, for longer than
its ``frozen_after_s`` is frozen (see :mod:`._monitor`); :meth:`SignalTrack.repeated`
tracks that and journals ``stale`` and ``fresh`` through the monitor's notes.

:meth:`SignalTrack.coverage` says over which source times the waiting samples can give
the grid a value (no step longer than ``max_gap`` in between), so that the monitor puts
on its grid only the stretches the samples cover: a stretch without samples, however
long its stamps say it is, costs nothing (see :meth:`ValveMonitor.process`).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ...data import resample_one
from ..store import to_datetime

__all__ = ["SNAP_S", "SignalTrack"]

#: Source time stamps within this of a grid point count as on it (OPC UA time stamps
#: reach Python as whole microseconds), s.
SNAP_S = 2e-6


@dataclass
class SignalTrack:
    """One signal's samples waiting to be resampled, and its repeated-value watch."""

    t: list[float] = field(default_factory=list)
    v: list[float] = field(default_factory=list)
    last_t: float | None = None
    last_v: float = math.nan  # the last accepted value ...
    since: float | None = None  # ... has been repeated since this source time
    frozen_after_s: float = math.inf
    frozen: bool = False
    n_frozen: int = 0  # repeated samples dropped while frozen

    def repeated(
        self, signal: str, t: float, value: float, notes: list[tuple[float, str, str]]
    ) -> bool:
        """Track a repeated value; True when the sample is dropped because it is frozen."""
        if value != self.last_v:
            if self.frozen:
                assert self.since is not None
                notes.append(
                    (
                        t,
                        "fresh",
                        f"{signal} moves again after {t - self.since:.4g} s at "
                        f"{self.last_v:.6g} ({self.n_frozen} repeated samples dropped)",
                    )
                )
                self.frozen, self.n_frozen = False, 0
            self.last_v, self.since = value, t
            return False
        if self.since is None:
            self.since = t
        if not self.frozen and t - self.since > self.frozen_after_s:
            self.frozen = True
            notes.append(
                (
                    t,
                    "stale",
                    f"{signal} frozen: the same value {value:.6g} since "
                    f"{to_datetime(self.since)} (over {self.frozen_after_s:.4g} s); its repeats "
                    "are dropped as missing",
                )
            )
        if self.frozen:
            self.n_frozen += 1
            self.last_t = t
        return self.frozen

    def coverage(self, t_from: float, max_gap: float) -> tuple[float, float] | None:
        """The first stretch of source time at or after ``t_from`` over which the waiting
        samples give a grid point a value: ``(start, end)``, or None when none does yet.

        A grid point has a value where a sample is, or between two samples at most
        ``max_gap`` apart (as :func:`~valvewatch.data.resample_one` bridges); the stretch
        ends at the last sample before a longer step, or at the last sample waiting.
        """
        t = self.t
        n = len(t)
        if n == 0:
            return None
        eps = 1e-6 * max_gap
        i = _first_at_or_after(t, t_from - SNAP_S)
        if i == n:
            return None
        start = t[i] if i == 0 or t[i] - t[i - 1] > max_gap + eps else t_from
        brk = np.flatnonzero(np.diff(np.asarray(t[i:])) > max_gap + eps)
        return start, t[i + int(brk[0]) if brk.size else n - 1]

    def drop_before(self, t_at: float) -> None:
        """Forget the samples that no grid point at or after ``t_at`` can need: all before
        the last one at or before it."""
        k = _first_at_or_after(self.t, t_at + SNAP_S) - 1
        if k > 0:
            del self.t[:k], self.v[:k]

    def take(
        self, anchor: float, dt: float, k0: int, k1: int, *, max_gap: float, policy: str
    ) -> NDArray[np.float64]:
        """The signal's values at grid points ``anchor + k dt``, ``k0 <= k < k1`` (NaN where
        it has none), keeping only the samples the next call can need: the last one at or
        before grid point ``k1`` and all after it."""
        t = np.asarray(self.t)
        # snap stamps within SNAP_S of the grid onto it
        kk = np.rint((t - anchor) / dt)
        on = anchor + kk * dt
        near = np.abs(t - on) <= SNAP_S
        n = k1 - k0
        if near.all() and kk[-1] - kk[0] == kk.size - 1 and kk[0] <= k0 and kk[-1] >= k1 - 1:
            # one sample on every grid point from kk[0] on: they are the values
            i0 = int(k0 - kk[0])
            g = np.array(self.v[i0 : i0 + n], dtype=np.float64)
            keep = int(min(k1 - kk[0], kk.size - 1))
        else:
            t = np.where(near, on, t)
            grid = anchor + np.arange(k0, k1, dtype=np.float64) * dt
            g, _ = resample_one(t, np.asarray(self.v), grid, dt=dt, max_gap=max_gap, policy=policy)
            nxt = anchor + k1 * dt
            keep = max(0, int(np.searchsorted(t, nxt + 1e-6 * dt, side="right")) - 1)
        del self.t[:keep], self.v[:keep]
        return g


def _first_at_or_after(t: list[float], x: float) -> int:
    """The index of the first of the sorted ``t`` at or after ``x`` (``len(t)``: none)."""
    return bisect.bisect_left(t, x)
