"""A per-valve alarm that behaves as ISA-18.2 / IEC 62682 describe.

The alarm is a pure state machine: :func:`step` takes the alarm's
:class:`AlarmStatus`, one event and the :class:`AlarmConfig`, and returns the new status
and the state transitions the event caused, each with its time and cause (the journal's
rows). Time is always passed in, in seconds (the monitor uses Unix time); nothing here
reads a clock, so a sequence of events always gives the same transitions.

Two layers, as in the standard:

* the **alarm condition** (is the valve faulty?), debounced from the window verdicts: it
  becomes active when ``on_count`` of the last ``on_window`` windows are faulty
  (on-delay; default 2 of 3) and clears after ``off_delay`` consecutive normal windows
  (off-delay; default 3);
* the **alarm state** that the operator sees and acts on:

  ====================  ==========================================================
  ``normal``            condition clear, nothing to acknowledge
  ``unacknowledged``    condition active, not yet acknowledged (annunciated)
  ``acknowledged``      condition active, acknowledged
  ``rtn_unacknowledged`` condition cleared before it was acknowledged
  ``latched``           (latching alarms) acknowledged, condition cleared, waiting for
                        the operator's reset (an acknowledgement)
  ``shelved``           hidden by the operator until a time; then back to the state the
                        condition calls for
  ``suppressed``        out of service: removed from annunciation until returned
  ====================  ==========================================================

A latching alarm (the default) never returns to ``normal`` without an acknowledgement
given after its condition cleared. Shelving and suppression hide the alarm but keep
following the condition, so that when the shelf expires (or the valve returns to
service) the alarm goes to the state the condition calls for: ``unacknowledged`` if it
is active (annunciated afresh), ``rtn_unacknowledged`` if an alarm raised before was
never reset, else ``normal``.

Chattering (``chatter_count`` activations of the condition within ``chatter_span_s``)
and alarm floods (more than :data:`FLOOD_LIMIT` alarms raised in 10 min across valves,
:func:`flood_count`) are counted, not acted on: they are reported for the operator and
the alarm-management review.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from ._events import (
    Acknowledge,
    AlarmEvent,
    RemoveFromService,
    ReturnToService,
    Shelve,
    Tick,
    Unshelve,
    Window,
)
from ._states import (
    HIDDEN,
    AlarmConfig,
    AlarmState,
    AlarmStatus,
    Transition,
    initial_status,
)

__all__ = [
    "FLOOD_LIMIT",
    "FLOOD_SPAN_S",
    "Acknowledge",
    "AlarmConfig",
    "AlarmEvent",
    "AlarmState",
    "AlarmStatus",
    "RemoveFromService",
    "ReturnToService",
    "Shelve",
    "Tick",
    "Transition",
    "Unshelve",
    "Window",
    "flood_count",
    "initial_status",
    "step",
]

#: Alarms raised within :data:`FLOOD_SPAN_S` above which the plant is in an alarm flood
#: (EEMUA 191 / ISA-18.2: more than 10 alarms in 10 minutes per operator).
FLOOD_LIMIT = 10
#: The span over which floods are counted, s.
FLOOD_SPAN_S = 600.0


# --- the machine ------------------------------------------------------------------------


def _visible_state(s: AlarmStatus, config: AlarmConfig) -> AlarmState:
    """The state the condition calls for when the alarm is shown again."""
    if s.active:
        return AlarmState.UNACKNOWLEDGED
    if s.latched:
        return AlarmState.RTN_UNACKNOWLEDGED if not s.acknowledged else AlarmState.LATCHED
    return AlarmState.NORMAL


def _move(
    s: AlarmStatus,
    new: AlarmState,
    t: float,
    cause: str,
    event: str,
    out: list[Transition],
    by: str = "",
) -> AlarmStatus:
    if new is not s.state:
        out.append(Transition(t, s.state, new, cause, event, by))
        s = replace(s, state=new)
    return s


def _window(s: AlarmStatus, ev: Window, config: AlarmConfig, out: list[Transition]) -> AlarmStatus:
    t = ev.time
    recent = (*s.recent, bool(ev.faulty))[-config.on_window :]
    run = 0 if ev.faulty else s.normal_run + 1
    acts = tuple(a for a in s.activations if t - a < config.chatter_span_s)
    s = replace(s, recent=recent, normal_run=run, activations=acts)
    n_faulty = sum(recent)
    hidden = s.state in HIDDEN
    if not s.active and n_faulty >= config.on_count:
        s = replace(s, active=True, activations=(*acts, t))
        cause = f"{n_faulty} of the last {len(recent)} windows faulty (on-delay)"
        if hidden:
            return s
        s = replace(s, latched=True, acknowledged=False, raised_at=t)
        return _move(s, AlarmState.UNACKNOWLEDGED, t, cause, "window", out)
    if s.active and run >= config.off_delay:
        s = replace(s, active=False)
        cause = f"{run} consecutive normal windows (off-delay)"
        if hidden:
            if s.acknowledged and not config.latching:
                s = replace(s, latched=False, acknowledged=False, raised_at=None)
            return s
        if s.state is AlarmState.UNACKNOWLEDGED:
            return _move(s, AlarmState.RTN_UNACKNOWLEDGED, t, cause, "window", out)
        if s.state is AlarmState.ACKNOWLEDGED:
            if config.latching:
                return _move(
                    s, AlarmState.LATCHED, t, cause + "; latched until reset", "window", out
                )
            s = replace(s, latched=False, acknowledged=False, raised_at=None)
            return _move(s, AlarmState.NORMAL, t, cause, "window", out)
    return s


def _expire(s: AlarmStatus, t: float, config: AlarmConfig, out: list[Transition]) -> AlarmStatus:
    if s.state is AlarmState.SHELVED and s.shelved_until is not None and t >= s.shelved_until:
        s = _show(replace(s, shelved_until=None), t)
        return _move(s, _visible_state(s, config), t, "shelf expired", "shelve_expired", out)
    return s


def _show(s: AlarmStatus, t: float) -> AlarmStatus:
    """Prepare the status for being shown again after shelving or suppression.

    An active condition is annunciated afresh (unacknowledged); it keeps its raising
    time if it was raised before it was hidden and never reset.
    """
    if s.active:
        raised = s.raised_at if (s.latched and s.raised_at is not None) else t
        return replace(s, latched=True, acknowledged=False, raised_at=raised)
    return s


def step(
    status: AlarmStatus, event: AlarmEvent, config: AlarmConfig | None = None
) -> tuple[AlarmStatus, tuple[Transition, ...]]:
    """Apply one event to an alarm.

    Parameters
    ----------
    status : AlarmStatus
        The alarm before the event.
    event : Window, Acknowledge, Shelve, Unshelve, RemoveFromService, ReturnToService or Tick
        What happened, with its time in s.
    config : AlarmConfig, optional
        Debouncing and counting (default :class:`AlarmConfig()`).

    Returns
    -------
    status : AlarmStatus
        The alarm after the event.
    transitions : tuple of Transition
        The state changes, in order (none when the event changes no state, e.g. an
        acknowledgement of a normal alarm). A shelf that expired before the event is
        expired first.
    """
    cfg = AlarmConfig() if config is None else config
    t = float(event.time)
    out: list[Transition] = []
    s = replace(status, last_time=t)
    s = _expire(s, t, cfg, out)
    st = s.state
    by = getattr(event, "by", "")
    if isinstance(event, Window):
        s = _window(s, event, cfg, out)
    elif isinstance(event, Acknowledge):
        if st is AlarmState.UNACKNOWLEDGED:
            s = replace(s, acknowledged=True)
            s = _move(s, AlarmState.ACKNOWLEDGED, t, "acknowledged", "acknowledge", out, by)
        elif st in (AlarmState.RTN_UNACKNOWLEDGED, AlarmState.LATCHED):
            s = replace(s, latched=False, acknowledged=False, raised_at=None)
            cause = "acknowledged" if st is AlarmState.RTN_UNACKNOWLEDGED else "reset"
            s = _move(s, AlarmState.NORMAL, t, cause, "acknowledge", out, by)
    elif isinstance(event, Shelve):
        if st is not AlarmState.SUPPRESSED:
            d = min(float(event.duration_s), cfg.max_shelve_s)
            until = t + d
            s = replace(s, shelved_until=until)
            cause = f"shelved for {_fmt_duration(d)}"
            if st is AlarmState.SHELVED:
                out.append(Transition(t, st, st, cause + " (shelf renewed)", "shelve", by))
            else:
                s = _move(s, AlarmState.SHELVED, t, cause, "shelve", out, by)
    elif isinstance(event, Unshelve):
        if st is AlarmState.SHELVED:
            s = _show(replace(s, shelved_until=None), t)
            s = _move(s, _visible_state(s, cfg), t, "unshelved", "unshelve", out, by)
    elif isinstance(event, RemoveFromService):
        if st is not AlarmState.SUPPRESSED:
            s = replace(s, shelved_until=None)
            s = _move(
                s,
                AlarmState.SUPPRESSED,
                t,
                "removed from service",
                "remove_from_service",
                out,
                by,
            )
    elif isinstance(event, ReturnToService):
        if st is AlarmState.SUPPRESSED:
            s = _show(s, t)
            s = _move(
                s,
                _visible_state(s, cfg),
                t,
                "returned to service",
                "return_to_service",
                out,
                by,
            )
    return s, tuple(replace(x, priority=cfg.priority) for x in out)


def _fmt_duration(d: float) -> str:
    if d % 3600 == 0:
        return f"{d / 3600:g} h"
    if d % 60 == 0:
        return f"{d / 60:g} min"
    return f"{d:g} s"


def flood_count(raised_at: Iterable[float], now: float, span_s: float = FLOOD_SPAN_S) -> int:
    """Alarms raised in the ``span_s`` seconds up to ``now`` (across valves).

    Parameters
    ----------
    raised_at : iterable of float
        Times at which alarms were raised (transitions into ``unacknowledged``), s.
    now : float
        The end of the span, s.
    span_s : float
        Length of the span, s (default 600: ISA-18.2's alarms per 10 minutes).

    Returns
    -------
    int
        The count; above :data:`FLOOD_LIMIT` the plant is in an alarm flood.

    Examples
    --------
    >>> flood_count([0.0, 150.0, 650.0], now=700.0)
    2
    """
    return sum(1 for t in raised_at if now - span_s < t <= now)
