"""What an operator is told about a fault: the valve's condition in words and what to do.

One table, :data:`ADVICE`, holds for every fault kind a diagnosis can name (the
hypotheses of ``valvewatch.diagnosis.HYPOTHESES``, ``unknown``) and for a valve
whose signals are lost (``signals_lost``) the recommended maintenance actions; the
monitor's alarms, ``valvewatch alarms``, the dashboard and ``detect``'s diagnosis take
their words from it. :func:`condition_words` says what changed on the valve, from the
diagnosed size and the healthy valve's value (:attr:`Hypothesis.baseline`), for
instance ``'friction rose from 5.0 % to about 10 % of stroke'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ADVICE", "Advice", "advice", "condition_words", "signals_lost_words"]


@dataclass(frozen=True)
class Advice:
    """The recommended action for one fault kind.

    Attributes
    ----------
    kind : str
        The fault kind (``'friction'``, ..., ``'unknown'``, ``'signals_lost'``).
    action : str
        What maintenance should do, in the imperative.
    """

    kind: str
    action: str


ADVICE: dict[str, Advice] = {
    a.kind: a
    for a in (
        Advice("friction", "check the packing, lubricate the stem"),
        Advice("pressure_offset", "check the I/P converter's calibration and the supply pressure"),
        Advice(
            "stroke_time",
            "check the air supply pressure and the air line for leaks or restrictions",
        ),
        Advice("time_constant", "check the positioner's tuning and the air line for restrictions"),
        Advice("sensor_bias", "recalibrate the position transmitter"),
        Advice("sensor_gain", "recalibrate the position transmitter's span"),
        Advice("healthy", "watch the next windows: the physical model names no fault yet"),
        Advice(
            "unknown",
            "inspect the valve, its positioner and air supply: no single fault explains it",
        ),
        Advice(
            "signals_lost",
            "check the transmitter, the gateway and the connection to the monitor",
        ),
    )
}


def advice(kind: str | None) -> str:
    """The recommended action for ``kind`` ('' for None or a kind not in :data:`ADVICE`)."""
    a = ADVICE.get(kind or "")
    return "" if a is None else a.action


def _about(x: float) -> str:
    """A diagnosed size with the precision it has: ``10``, ``9.7``, ``3``, ``0.35``."""
    return f"{x:.0f}" if abs(x) >= 10 else f"{x:.2g}"


def _changed(what: str, old: float | None, new: float, unit: str) -> str:
    if old is None or not math.isfinite(old):
        return f"{what} about {_about(new)} {unit}"
    verb = "rose" if new >= old else "fell"
    return f"{what} {verb} from {old:.1f} {unit} to about {_about(new)} {unit}"


def condition_words(
    fault: str | None, size: float | None, unit: str | None, baseline: float | None = None
) -> str:
    """The valve's condition in words, from a diagnosis's top hypothesis.

    Parameters
    ----------
    fault : str or None
        The fault kind (``'friction'``, ``'pressure_offset'``, ..., ``'unknown'``).
    size, unit : float or None, str or None
        The diagnosed size and its unit (``Hypothesis.size``, ``Hypothesis.unit``).
    baseline : float, optional
        The healthy valve's value in ``unit`` (``Hypothesis.baseline``).

    Returns
    -------
    str
        For instance ``'friction rose from 5.0 % to about 10 % of stroke'``,
        ``'input pressure about 5 kPa low'``; '' without a fault.

    Examples
    --------
    >>> condition_words("friction", 9.96, "% of stroke", 5.0)
    'friction rose from 5.0 % to about 10 % of stroke'
    >>> condition_words("pressure_offset", -5.2, "kPa", 0.0)
    'input pressure about 5.2 kPa low'
    >>> condition_words("stroke_time", 3.04, "s", 2.0)
    'stroke time rose from 2.0 s to about 3 s'
    """
    if fault is None:
        return ""
    if fault == "unknown":
        return "a fault no single cause explains (the residual stays high under every one)"
    if fault == "healthy":
        return "the residual is high but the physical model names no fault"
    if size is None or not math.isfinite(size):
        return f"{fault.replace('_', ' ')} (size not estimated)"
    if fault == "friction":
        return _changed("friction", baseline, size, "%") + " of stroke"
    if fault == "pressure_offset":
        side = "high" if size >= 0 else "low"
        name = "input pressure" if unit == "kPa" else "input"
        return f"{name} about {_about(abs(size))} {unit} {side}"
    if fault == "stroke_time":
        return _changed("stroke time", baseline, size, "s")
    if fault == "time_constant":
        return _changed("time constant", baseline, size, "s")
    if fault == "sensor_bias":
        side = "high" if size >= 0 else "low"
        return f"position transmitter reads about {_about(abs(size))} % of stroke {side}"
    if fault == "sensor_gain":
        more = "more" if size >= 1 else "less"
        return (
            f"position transmitter reads about {_about(100 * abs(size - 1))} % {more} "
            "travel than the stem makes"
        )
    return f"{fault.replace('_', ' ')} of about {_about(size)} {unit or ''}".rstrip()


def signals_lost_words(since: str | None) -> str:
    """A stale valve's condition: ``'signals lost since 14:02'`` (``since`` already
    formatted by the caller, None when unknown)."""
    return "signals lost" if since is None else f"signals lost since {since}"
