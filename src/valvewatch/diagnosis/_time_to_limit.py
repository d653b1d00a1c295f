"""The time left until a ramping fault reaches a maintenance limit.

A ramp hypothesis (:mod:`~valvewatch.diagnosis._ramp`) reports the fault's size now, at
the last diagnosed sample, and its rate per hour with a 95 % interval. Continued at that
rate, the size reaches a limit ``L`` the user sets after::

    t = (L - size) / rate   hours

The limit bounds the size away from the healthy value (the hypothesis's ``baseline``, 0
where it has none, as for an input offset or a sensor bias): a limit above the healthy
value is a maximum, one below it a minimum. A size already at or past the limit has
reached it (0 h); a ramp moving away from the limit, or not moving, never reaches it
(None). The interval is that of the rate carried through ``t``: the earliest time at the
interval's fast end, the latest at its slow end (infinite when the interval allows a rate
that does not approach the limit). It does not carry the size's own uncertainty, and it
assumes the fault keeps growing linearly, which a wearing valve need not do: it is a
forecast for planning maintenance, to be read again after the next record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._errors import ParameterError, check_param
from ._diagnose import Hypothesis

__all__ = ["TimeToLimit", "hours_to_limit", "time_to_limit"]


@dataclass(frozen=True)
class TimeToLimit:
    """When a ramping fault reaches a maintenance limit.

    Attributes
    ----------
    fault : str
        The hypothesis's kind (``'friction'``, ``'pressure_offset'``, ...).
    limit : float
        The limit, in ``unit``.
    unit : str or None
        The size's unit.
    size, rate : float
        The size now and its rate, ``unit`` per hour.
    hours : float or None
        Hours from the last diagnosed sample until the size reaches the limit: 0 when it
        already has, None when the ramp does not approach it.
    interval_h : (float, float) or None
        Earliest and latest hours from the rate's 95 % interval (the latest ``inf`` when
        the interval allows a ramp that never reaches the limit); None when the diagnosis
        gave no rate interval or the limit is not approached.
    reached : bool
        The size is already at or past the limit.
    """

    fault: str
    limit: float
    unit: str | None
    size: float
    rate: float
    hours: float | None
    interval_h: tuple[float, float] | None
    reached: bool

    def to_dict(self) -> dict[str, object]:
        """The fields as JSON values (an infinite latest time is None)."""
        iv = None
        if self.interval_h is not None:
            iv = [x if math.isfinite(x) else None for x in self.interval_h]
        return {
            "fault": self.fault, "limit": self.limit, "unit": self.unit, "size": self.size,
            "rate": self.rate, "hours": self.hours, "interval_h": iv, "reached": self.reached,
        }  # fmt: skip


def _hours(size: float, rate: float, limit: float, upward: bool) -> float | None:
    gap = limit - size
    if (gap <= 0.0) if upward else (gap >= 0.0):
        return 0.0
    if (rate > 0.0) if upward else (rate < 0.0):
        return gap / rate
    return None


def hours_to_limit(size: float, rate: float, limit: float, healthy: float = 0.0) -> float | None:
    """Hours until ``size`` changing at ``rate`` per hour reaches ``limit``.

    ``limit`` is a maximum when above ``healthy``, a minimum when below. 0 when the size
    is already at or past it, None when the rate does not approach it.

    Examples
    --------
    >>> hours_to_limit(10.0, 2.0, 15.0, healthy=5.0)
    2.5
    >>> hours_to_limit(-3.0, -0.5, -5.0), hours_to_limit(10.0, -1.0, 15.0)
    (4.0, None)
    """
    for name, v in (("size", size), ("rate", rate), ("limit", limit), ("healthy", healthy)):
        check_param("hours_to_limit", name, math.isfinite(v), "a finite number", v)
    check_param("hours_to_limit", "limit", limit != healthy,
                "a limit other than the healthy value", limit)  # fmt: skip
    return _hours(size, rate, limit, limit > healthy)


def time_to_limit(hypothesis: Hypothesis, limit: float) -> TimeToLimit:
    """The time left until a ramp hypothesis of a diagnosis reaches ``limit`` (in the
    hypothesis's unit: % of stroke for friction, kPa or the input's unit for an input
    offset, seconds for a stroke time).

    Raises :class:`~valvewatch.ParameterError` when the hypothesis is not a ramp (a
    constant fault has no time to a limit), or the limit is not a finite number other
    than the healthy value.
    """
    h = hypothesis
    size, rate = h.size, h.rate
    if h.mode != "ramp" or size is None or rate is None:
        raise ParameterError(parameter="hypothesis", expected="a ramp hypothesis (mode 'ramp')",
                             given=f"{h.fault} ({h.mode})", owner="time_to_limit")  # fmt: skip
    healthy = 0.0 if h.baseline is None else float(h.baseline)
    hours = hours_to_limit(size, rate, limit, healthy)
    reached = hours == 0.0
    interval = None
    if h.rate_interval is not None and hours is not None:
        up = limit > healthy
        slow, fast = (min(h.rate_interval), max(h.rate_interval))
        if not up:
            slow, fast = fast, slow
        early = _hours(size, fast, limit, up)
        late = _hours(size, slow, limit, up)
        interval = (
            hours if early is None else min(early, hours),
            math.inf if late is None else max(late, hours),
        )
    return TimeToLimit(h.fault, float(limit), h.unit, float(size), float(rate), hours,
                       interval, reached)  # fmt: skip
