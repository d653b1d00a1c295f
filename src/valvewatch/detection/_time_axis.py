"""The time axis a detection result carries: when each window was, on the wall clock.

A record read from a file is a sequence of samples on a fixed grid of step ``dt``, with
the samples inside gaps left out (a gap ends a segment). :class:`TimeAxis` keeps what is
needed to say where a window lies in the whole record: the time of every sample, the
time of the record's first sample (so that sample indices count the samples a gap left
out), and the date-time of time zero when the file had date-time stamps.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from datetime import datetime, timedelta

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError

__all__ = ["TimeAxis"]

_FRACTION = re.compile(r"(\.\d{6})\d+")


def _parse_origin(text: str) -> datetime:
    # datetime.fromisoformat takes at most microseconds; pandas may write nanoseconds
    try:
        return datetime.fromisoformat(_FRACTION.sub(r"\1", text.strip()).replace("Z", "+00:00"))
    except ValueError:
        raise ParameterError(
            f"The 'origin' parameter of TimeAxis must be an ISO 8601 date-time. Got {text!r}."
        ) from None


@dataclass(frozen=True, eq=False)
class TimeAxis:
    """Times of the samples of one record, and the wall clock they count from.

    Parameters
    ----------
    time_s : array_like of shape (n_samples,)
        Time of each sample of the record as processed, s: seconds from ``origin``
        when it is given, else the record's own seconds. Increasing; jumps over gaps.
    dt : float
        Sample time, s.
    origin : str, optional
        ISO 8601 date-time of ``time_s == 0`` when the record had date-time stamps (with
        its zone when the stamps had one; the data layer gives it in UTC then). Without
        it, times are reported as seconds.
    first_s : float, optional
        Time of sample 0 of the whole record, s (default ``time_s[0]``): sample indices
        count grid steps from it, so that the samples left out in a gap, or before the
        selected part of a file, are counted.

    Examples
    --------
    >>> ax = TimeAxis([0.0, 1.0, 5.0, 6.0], dt=1.0, origin="2024-06-27T21:55:00+02:00")
    >>> ax.index(2), ax.stamp(5.0)
    (5, '2024-06-27T21:55:05+02:00')
    """

    time_s: NDArray[np.float64]
    dt: float
    origin: str | None = None
    first_s: float | None = None

    def __post_init__(self) -> None:
        t = np.ascontiguousarray(self.time_s, dtype=np.float64)
        if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
            raise ParameterError(
                "The 'time_s' parameter of TimeAxis must be a non-empty 1-D array of finite "
                f"times. Got shape {t.shape}."
            )
        object.__setattr__(self, "time_s", t)
        dt = self.dt
        if not (isinstance(dt, int | float) and not isinstance(dt, bool) and math.isfinite(dt)):
            raise ParameterError(f"The 'dt' parameter of TimeAxis must be a number. Got {dt!r}.")
        if dt <= 0:
            raise ParameterError(f"The 'dt' parameter of TimeAxis must be positive. Got {dt!r}.")
        object.__setattr__(self, "dt", float(dt))
        first = float(t[0]) if self.first_s is None else float(self.first_s)
        if not math.isfinite(first) or first > t[0] + 1e-6 * self.dt:
            raise ParameterError(
                "The 'first_s' parameter of TimeAxis must be a finite time at or before the "
                f"first sample ({t[0]:g} s). Got {self.first_s!r}."
            )
        object.__setattr__(self, "first_s", first)
        if self.origin is not None:
            _parse_origin(self.origin)

    @property
    def n_samples(self) -> int:
        return int(self.time_s.size)

    @property
    def has_clock(self) -> bool:
        """True when times are date-times (the record had date-time stamps)."""
        return self.origin is not None

    def index(self, k: int | ArrayLike) -> int | NDArray[np.int64]:
        """Index in the whole record (grid steps from ``first_s``) of the samples ``k``."""
        ka = np.asarray(k, dtype=np.int64)
        out = np.rint((self.time_s[ka] - float(self.first_s)) / self.dt).astype(np.int64)  # type: ignore[arg-type]
        return int(out) if out.ndim == 0 else out

    def stamp(self, t_s: float) -> str | float:
        """The time ``t_s`` (s, on this axis) as ISO 8601 text, or as seconds without a clock."""
        if self.origin is None:
            return float(t_s)
        when = _parse_origin(self.origin) + timedelta(seconds=round(float(t_s), 6))
        return when.isoformat()

    def window_times(self, start: int, end: int) -> tuple[str | float, str | float]:
        """Wall-clock start and end of the window of samples ``start:end`` (end exclusive:
        the time of its last sample plus one sample time)."""
        return self.stamp(self.time_s[start]), self.stamp(self.time_s[end - 1] + self.dt)
