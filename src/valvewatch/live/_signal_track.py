"""One monitored signal: its samples waiting to be resampled, and the frozen-value watch.

A signal whose value repeats exactly, with advancing source time stamps, for longer than
its ``frozen_after_s`` is frozen (see :mod:`._monitor`); :meth:`SignalTrack.repeated`
tracks that and journals ``stale`` and ``fresh`` through the monitor's notes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ._store import to_datetime

__all__ = ["SignalTrack"]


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
