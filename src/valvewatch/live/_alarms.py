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

import enum
import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

from .._errors import check_param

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


class AlarmState(enum.StrEnum):
    """The states of an alarm (ISA-18.2 / IEC 62682)."""

    NORMAL = "normal"
    UNACKNOWLEDGED = "unacknowledged"
    ACKNOWLEDGED = "acknowledged"
    RTN_UNACKNOWLEDGED = "rtn_unacknowledged"
    LATCHED = "latched"
    SHELVED = "shelved"
    SUPPRESSED = "suppressed"


_HIDDEN = (AlarmState.SHELVED, AlarmState.SUPPRESSED)


@dataclass(frozen=True)
class AlarmConfig:
    """How an alarm is debounced and counted.

    Parameters
    ----------
    on_count, on_window : int
        On-delay: the condition becomes active when at least ``on_count`` of the last
        ``on_window`` window verdicts are faulty (default 2 of 3).
    off_delay : int
        Off-delay: consecutive normal windows after which an active condition clears
        (default 3).
    latching : bool
        Latching alarm (default): after an acknowledged alarm's condition clears it
        stays ``latched`` until reset by an acknowledgement.
    chatter_count : int
        Activations of the condition within ``chatter_span_s`` that make the alarm
        chattering (default 3).
    chatter_span_s : float
        The span over which activations are counted, s (default 600).
    max_shelve_s : float
        Longest allowed shelving, s (default 7 days).
    """

    on_count: int = 2
    on_window: int = 3
    off_delay: int = 3
    latching: bool = True
    chatter_count: int = 3
    chatter_span_s: float = 600.0
    max_shelve_s: float = 7 * 86400.0

    def __post_init__(self) -> None:
        o = "AlarmConfig"
        for name in ("on_count", "on_window", "off_delay", "chatter_count"):
            v = getattr(self, name)
            check_param(o, name, _posint(v), "a positive integer", v)
        check_param(
            o,
            "on_count",
            self.on_count <= self.on_window,
            f"at most on_window ({self.on_window})",
            self.on_count,
        )
        for name in ("chatter_span_s", "max_shelve_s"):
            v = getattr(self, name)
            check_param(o, name, _posnum(v), "a positive number of seconds", v)
        check_param(o, "latching", isinstance(self.latching, bool), "True or False", self.latching)


def _posint(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


def _posnum(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def _check_time(owner: str, t: object) -> None:
    check_param(
        owner,
        "time",
        isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t),
        "a finite time in seconds",
        t,
    )


# --- events ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Window:
    """A window verdict of the detector: ``faulty`` or not, at ``time`` (its end), s."""

    time: float
    faulty: bool

    def __post_init__(self) -> None:
        _check_time("Window", self.time)


@dataclass(frozen=True)
class Acknowledge:
    """The operator acknowledges (or, for a latched alarm, resets) the alarm."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        _check_time("Acknowledge", self.time)


@dataclass(frozen=True)
class Shelve:
    """The operator shelves the alarm for ``duration_s`` seconds."""

    time: float
    duration_s: float
    by: str = ""

    def __post_init__(self) -> None:
        _check_time("Shelve", self.time)
        check_param(
            "Shelve", "duration_s", _posnum(self.duration_s), "a positive number", self.duration_s
        )


@dataclass(frozen=True)
class Unshelve:
    """The operator takes the alarm off the shelf before it expires."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        _check_time("Unshelve", self.time)


@dataclass(frozen=True)
class RemoveFromService:
    """The alarm is taken out of service (suppressed), e.g. for maintenance."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        _check_time("RemoveFromService", self.time)


@dataclass(frozen=True)
class ReturnToService:
    """The alarm is returned to service."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        _check_time("ReturnToService", self.time)


@dataclass(frozen=True)
class Tick:
    """Time passes with no verdict (lets a shelf expire on time)."""

    time: float

    def __post_init__(self) -> None:
        _check_time("Tick", self.time)


AlarmEvent = Window | Acknowledge | Shelve | Unshelve | RemoveFromService | ReturnToService | Tick


# --- status and transitions ------------------------------------------------------------


@dataclass(frozen=True)
class AlarmStatus:
    """Everything the alarm remembers; JSON-able through :meth:`to_dict`.

    Attributes
    ----------
    state : AlarmState
        What the operator sees.
    active : bool
        The debounced alarm condition.
    recent : tuple of bool
        The last ``on_window`` window verdicts (True: faulty), oldest first.
    normal_run : int
        Consecutive normal windows since the last faulty one.
    latched : bool
        An alarm was raised and not yet reset (it must be acknowledged after its
        condition cleared before the alarm is ``normal``).
    acknowledged : bool
        The raised alarm has been acknowledged.
    raised_at : float or None
        When the current alarm was raised, s.
    shelved_until : float or None
        When the shelf expires, s.
    activations : tuple of float
        Times of the condition's activations within the chatter span, s.
    last_time : float or None
        Time of the last event, s.
    """

    state: AlarmState = AlarmState.NORMAL
    active: bool = False
    recent: tuple[bool, ...] = ()
    normal_run: int = 0
    latched: bool = False
    acknowledged: bool = False
    raised_at: float | None = None
    shelved_until: float | None = None
    activations: tuple[float, ...] = field(default=())
    last_time: float | None = None

    def chattering(self, config: AlarmConfig) -> bool:
        """Whether the condition activated ``chatter_count`` times within the span."""
        return len(self.activations) >= config.chatter_count

    def to_dict(self) -> dict[str, object]:
        """A JSON-able dict (the store keeps it); :meth:`from_dict` reads it back."""
        return {
            "state": self.state.value,
            "active": self.active,
            "recent": list(self.recent),
            "normal_run": self.normal_run,
            "latched": self.latched,
            "acknowledged": self.acknowledged,
            "raised_at": self.raised_at,
            "shelved_until": self.shelved_until,
            "activations": list(self.activations),
            "last_time": self.last_time,
        }

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> AlarmStatus:
        """Read what :meth:`to_dict` wrote."""
        try:
            return cls(
                state=AlarmState(str(d["state"])),
                active=bool(d["active"]),
                recent=tuple(bool(x) for x in d["recent"]),  # type: ignore[attr-defined]
                normal_run=int(d["normal_run"]),  # type: ignore[call-overload]
                latched=bool(d["latched"]),
                acknowledged=bool(d["acknowledged"]),
                raised_at=_opt_float(d["raised_at"]),
                shelved_until=_opt_float(d["shelved_until"]),
                activations=tuple(float(x) for x in d["activations"]),  # type: ignore[attr-defined]
                last_time=_opt_float(d["last_time"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            from .._errors import DataError

            raise DataError(f"malformed alarm status {d!r}: {exc}") from None


def _opt_float(x: object) -> float | None:
    return None if x is None else float(x)  # type: ignore[arg-type]


def initial_status() -> AlarmStatus:
    """A new alarm: normal, condition clear."""
    return AlarmStatus()


@dataclass(frozen=True)
class Transition:
    """One change of the alarm state: the journal's row.

    Attributes
    ----------
    time : float
        When, s.
    from_state, to_state : AlarmState
    cause : str
        Why, in words (the event and the rule that fired).
    event : str
        The kind of event: ``window``, ``acknowledge``, ``shelve``, ``unshelve``,
        ``shelve_expired``, ``remove_from_service``, ``return_to_service``.
    by : str
        Who (for operator actions).
    """

    time: float
    from_state: AlarmState
    to_state: AlarmState
    cause: str
    event: str
    by: str = ""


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
    hidden = s.state in _HIDDEN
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
    return s, tuple(out)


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
