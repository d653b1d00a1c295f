"""The valve health figures a positioner shows, from what the loop's record has.

* travel: the accumulated movement, % of span (a percent of span up and down again is
  two percent of travel): of the measured position when the record has one, else of
  the OP (the travel the controller asked for; a sticking valve travels less);
* reversals: changes of direction larger than a hysteresis band (six times the
  signal's noise and at least 0.1 % of span, so that noise is not counted);
* time at the limits: samples at or beyond 0.5 % of either end of the span;
* time in manual: samples the controller was not in automatic.

Travel and reversals are counted within the record's contiguous stretches of data,
never across a gap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..data import LoopRecord
from ._signals import noise_std

__all__ = ["LIMIT_BAND_PCT", "ValveHealth", "count_reversals", "valve_health"]

#: Within this much of 0 or 100 % of span the valve is at a limit.
LIMIT_BAND_PCT = 0.5
MIN_HYSTERESIS_PCT = 0.1


@dataclass(frozen=True)
class ValveHealth:
    """Travel, reversals, time at the limits and in manual of one record."""

    travel_pct: float
    reversals: int
    time_at_limits_s: float
    time_in_manual_s: float
    signal: str

    def to_dict(self) -> dict[str, object]:
        return {
            "travel_pct": self.travel_pct,
            "reversals": self.reversals,
            "time_at_limits_s": self.time_at_limits_s,
            "time_in_manual_s": self.time_in_manual_s,
            "signal": self.signal,
        }


@njit(cache=True)
def count_reversals(x: NDArray[np.float64], band: float) -> int:
    """Changes of direction of ``x`` by more than ``band`` (a hysteresis counter).

    Examples
    --------
    >>> import numpy as np
    >>> count_reversals(np.array([0.0, 1, 2, 1.5, 3, 1, 2]), 0.8)
    2
    """
    if x.size < 2:
        return 0
    hi = lo = x[0]
    direction = 0
    count = 0
    for v in x[1:]:
        if direction >= 0:
            if v > hi:
                hi = v
            elif hi - v > band:
                if direction == 1:
                    count += 1
                direction, lo = -1, v
        if direction <= 0:
            if v < lo:
                lo = v
            elif v - lo > band:
                if direction == -1:
                    count += 1
                direction, hi = 1, v
    return count


def _data_segments(record: LoopRecord) -> tuple[tuple[int, int], ...]:
    rep = record.report
    if rep is not None and rep.segments and rep.segments[-1][1] == record.n_samples:
        return tuple(rep.segments)
    return ((0, record.n_samples),)


def valve_health(record: LoopRecord) -> ValveHealth:
    """The health figures of a loop record (see the module's notes)."""
    x: NDArray[np.float64] = record.position if record.position is not None else record.op
    which = "position" if record.position is not None else "op"
    segs = _data_segments(record)
    travel = sum(float(np.sum(np.abs(np.diff(x[a:b])))) for a, b in segs)
    band = max(6.0 * noise_std(x), MIN_HYSTERESIS_PCT)
    rev = sum(int(count_reversals(np.ascontiguousarray(x[a:b]), band)) for a, b in segs)
    if record.op_in_span or record.position is not None:
        at = int(np.count_nonzero((x <= LIMIT_BAND_PCT) | (x >= 100.0 - LIMIT_BAND_PCT)))
    else:
        at = 0
    return ValveHealth(
        travel_pct=travel,
        reversals=rev,
        time_at_limits_s=at * record.dt,
        time_in_manual_s=record.manual_samples * record.dt,
        signal=which,
    )
