"""Durations (``8h``, ``1h30m``) and points in time (ISO 8601, or a duration ago)."""

from __future__ import annotations

import datetime as _dt
import math
import re

from .._errors import ParameterError

__all__ = ["parse_duration", "parse_time"]

_UNITS = {"s": 1.0, "m": 60.0, "h": 3600.0, "d": 86400.0, "w": 604800.0}
_EARLIEST = -62135596800.0  # 0001-01-01T00:00:00Z
_LATEST = 253402300799.0  # 9999-12-31T23:59:59Z
_PART = re.compile(r"(\d+(?:\.\d*)?|\.\d+)([smhdw])")


def parse_duration(text: str) -> float:
    """A duration in seconds from ``90s``, ``30m``, ``8h``, ``1h30m``, ``2d`` or plain seconds.

    Examples
    --------
    >>> parse_duration("8h"), parse_duration("1h30m"), parse_duration("45")
    (28800.0, 5400.0, 45.0)
    """
    t = text.strip().lower().replace(" ", "")
    try:
        v = float(t)
    except ValueError:
        pos, v = 0, 0.0
        for m in _PART.finditer(t):
            if m.start() != pos:
                break
            v += float(m.group(1)) * _UNITS[m.group(2)]
            pos = m.end()
        if pos != len(t) or not t:
            raise ParameterError(
                f"expected a duration such as 90s, 30m, 8h, 1h30m or 2d, got {text!r}"
            ) from None
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"expected a positive duration, got {text!r}")
    return v


def parse_time(text: str, now: float) -> float:
    """A point in time, Unix s: ISO 8601 (UTC unless it has an offset) or a duration ago.

    Examples
    --------
    >>> parse_time("2026-12-15T10:00:00Z", now=0.0)
    1797328800.0
    >>> parse_time("2h", now=10000.0)
    2800.0
    """
    t = text.strip()
    try:
        d = _dt.datetime.fromisoformat(t.replace("Z", "+00:00").replace("z", "+00:00"))
    except ValueError:
        try:
            v = now - parse_duration(t)
        except ParameterError:
            raise ParameterError(
                f"expected a date-time (ISO 8601, e.g. 2026-12-15T10:00) or a duration ago "
                f"(e.g. 2h), got {text!r}"
            ) from None
    else:
        if d.tzinfo is None:
            d = d.replace(tzinfo=_dt.UTC)
        v = d.timestamp()
    # the stores and the reports turn times back into dates: the calendar's years only
    if not (math.isfinite(v) and _EARLIEST <= v <= _LATEST):
        raise ParameterError(f"expected a time in the years 1..9999 (UTC), got {text!r}")
    return v
