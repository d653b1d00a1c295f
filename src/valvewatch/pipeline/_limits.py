"""Maintenance limits at detection: when a ramping fault the diagnosis reports reaches them.

``valvewatch detect --limit KIND=VALUE`` and ``detect_record(..., limits=...)`` take one
or more limits, each a fault kind of the diagnosis (:func:`valvewatch.diagnosis.
hypothesis_kinds` without ``'healthy'``) and a value in that kind's unit (% of stroke
for friction and a sensor bias, the input's unit for an input offset, seconds for a
stroke time or time constant, a ratio for a sensor gain). :func:`check_limits` refuses,
before any work, an unknown kind, a value that is not a finite number, and a value equal
to the model's healthy value of that kind (which bounds nothing).

After the diagnosis, :func:`forecast_limits` gives each limit a :class:`LimitForecast`:
when the diagnosis reports a ramp of that kind (the diagnosis is not "unknown fault", the
kind is among those the record cannot tell from the best, and the BIC kept its ramp
version), the :class:`~valvewatch.diagnosis.TimeToLimit` of that ramp and one line such as
"friction reaches 20 % of stroke in about 14 h (9-31 h)"; otherwise no forecast, and the
line says why (no diagnosis, another fault, a constant fault) without a number of hours.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .._errors import ParameterError

if TYPE_CHECKING:  # the diagnosis (scipy, numba) only when limits are given
    from ..diagnosis import Diagnosis, Hypothesis, PhysicalFit, TimeToLimit

__all__ = ["LimitForecast", "check_limits", "forecast_limits"]

#: What ``limits`` may be: a mapping of kind to value, or (kind, value) pairs.
Limits = Mapping[str, float] | Iterable[tuple[str, float]]


@dataclass(frozen=True)
class LimitForecast:
    """One maintenance limit and when the diagnosed ramp reaches it.

    Attributes
    ----------
    fault : str
        The fault kind the limit is on (``'friction'``, ``'pressure_offset'``, ...).
    limit : float
        The limit, in ``unit``.
    unit : str or None
        The kind's unit for this valve (without a healthy fit: the kind's own, kPa for an
        input offset).
    forecast : TimeToLimit or None
        When the diagnosed ramp reaches the limit; None when the diagnosis reports no
        ramp of this kind.
    note : str
        One line in words: the time left, or why there is none.
    """

    fault: str
    limit: float
    unit: str | None
    forecast: TimeToLimit | None
    note: str

    def to_dict(self) -> dict[str, Any]:
        """``{"fault", "limit", "unit", "note", "forecast"}``, the forecast as
        :meth:`TimeToLimit.to_dict` (None without a ramp)."""
        f = None if self.forecast is None else self.forecast.to_dict()
        return {"fault": self.fault, "limit": self.limit, "unit": self.unit,
                "note": self.note, "forecast": f}  # fmt: skip


def _words(kind: str) -> str:
    return kind.replace("_", " ")


def _amount(value: float, unit: str | None, fmt: str = "g") -> str:
    """A limit as given (``fmt`` g), or a fitted size to three digits (``fmt`` .3g)."""
    return f"{value:{fmt}}" if unit in (None, "ratio") else f"{value:{fmt}} {unit}"


def _refuse(expected: str, kind: str, value: object) -> ParameterError:
    shown = f"{kind}={value:g}" if isinstance(value, int | float) else f"{kind}={value!r}"
    return ParameterError(parameter="limits", expected=expected, given=(kind, value),
                          shown=shown, owner="detect_record")  # fmt: skip


def check_limits(
    limits: Limits | None, healthy: PhysicalFit | None
) -> tuple[tuple[str, float], ...]:
    """The limits as ``(kind, value)`` pairs, checked (see the module notes).

    Parameters
    ----------
    limits : mapping of str to float, or iterable of (str, float), or None
        The limits (None or empty: none).
    healthy : PhysicalFit or None
        The model's healthy valve, whose values the limits must differ from (None: not
        checked, the model has none and there will be no diagnosis).

    Raises
    ------
    ParameterError
        Naming the ``limits`` parameter and the ``KIND=VALUE`` refused.
    """
    if not limits:
        return ()
    pairs = list(limits.items() if isinstance(limits, Mapping) else limits)
    from ..diagnosis import hypothesis_kind, hypothesis_kinds

    kinds = [k for k in hypothesis_kinds() if k != "healthy"]
    out = []
    for kind, value in pairs:
        if kind not in kinds:
            raise _refuse(f"KIND=VALUE with KIND one of {', '.join(kinds)}", kind, value)
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise _refuse("KIND=VALUE with a finite number as VALUE", kind, value)
        base = None if healthy is None else hypothesis_kind(kind).baseline(healthy)
        if base is not None and float(value) == base:
            raise _refuse(f"a limit other than the healthy valve's {_words(kind)} ({base:g})",
                          kind, value)  # fmt: skip
        out.append((kind, float(value)))
    return tuple(out)


def _hours(h: float) -> str:
    return f"{h:.2g}" if h < 100 else f"{h:.0f}"


def _time_left(t: TimeToLimit) -> str:
    what = f"{_words(t.fault)} {{}} {_amount(t.limit, t.unit)}"
    if t.reached:
        now = _amount(t.size, t.unit, ".3g")
        return what.format("is already at or past") + f" (about {now} now)"
    if t.hours is None:
        return what.format("does not reach") + (
            f": its ramp moves away from it (about {_amount(t.size, t.unit, '.3g')} now, "
            f"{t.rate:+.3g} {t.unit or ''}/h)"
        )
    text = what.format("reaches") + f" in about {_hours(t.hours)} h"
    if t.interval_h is None:
        return text
    early, late = t.interval_h
    if math.isinf(late):
        return text + (
            f" ({_hours(early)} h or later: the rate's 95 % interval includes a ramp "
            "that never reaches it)"
        )
    return text + f" ({_hours(early)}-{_hours(late)} h)"


def _ramp_of(diagnosis: Diagnosis, kind: str) -> tuple[Hypothesis | None, str]:
    """The ramp hypothesis of ``kind`` the diagnosis reports, or None and why not."""
    if diagnosis.unknown:
        return None, "the diagnosis is an unknown fault"
    if kind not in diagnosis.group:
        return None, f"the diagnosed fault is {' or '.join(diagnosis.group)}, not {kind}"
    h = diagnosis.hypothesis(kind)
    if h.mode != "ramp":
        size = "" if h.size is None else f", about {_amount(h.size, h.unit, '.3g')},"
        return None, f"the diagnosis fits {_words(kind)} as a constant size{size} not a ramp"
    return h, ""


def forecast_limits(
    limits: Iterable[tuple[str, float]],
    diagnosis: Diagnosis | None,
    note: str,
    healthy: PhysicalFit | None,
) -> tuple[LimitForecast, ...]:
    """One :class:`LimitForecast` per checked limit (:func:`check_limits`).

    Parameters
    ----------
    limits : iterable of (str, float)
        The checked limits.
    diagnosis : Diagnosis or None
        The record's diagnosis (None: there is none, ``note`` says why).
    note : str
        The diagnosis's one line.
    healthy : PhysicalFit or None
        The healthy valve (for the unit of a kind the diagnosis does not give).

    Returns
    -------
    tuple of LimitForecast
        In the order of ``limits``.
    """
    out = []
    for kind, value in limits:
        from ..diagnosis import hypothesis_kind, hypothesis_unit

        entry = hypothesis_kind(kind)
        unit = entry.unit if healthy is None else hypothesis_unit(entry, healthy)
        h, why = (None, note) if diagnosis is None else _ramp_of(diagnosis, kind)
        if h is None:
            line = f"no {_words(kind)} ramp found, so no time to {_amount(value, unit)} ({why})"
            out.append(LimitForecast(kind, value, unit, None, line))
            continue
        from ..diagnosis import time_to_limit

        t = time_to_limit(h, value)
        out.append(LimitForecast(kind, value, t.unit, t, _time_left(t)))
    return tuple(out)
