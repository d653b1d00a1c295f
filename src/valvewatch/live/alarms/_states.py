"""The alarm's states, configuration, remembered status and transitions (ISA-18.2).

The values :func:`valvewatch.live.step` works on; the machine itself is in
:mod:`valvewatch.live.alarms._alarm`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from ..._validation import check_param, is_finite_real

__all__ = [
    "HIDDEN",
    "PRIORITIES",
    "AlarmConfig",
    "AlarmState",
    "AlarmStatus",
    "Transition",
    "check_time",
    "initial_status",
    "positive_number",
]


class AlarmState(enum.StrEnum):
    """The states of an alarm (ISA-18.2 / IEC 62682)."""

    NORMAL = "normal"
    UNACKNOWLEDGED = "unacknowledged"
    ACKNOWLEDGED = "acknowledged"
    RTN_UNACKNOWLEDGED = "rtn_unacknowledged"
    LATCHED = "latched"
    SHELVED = "shelved"
    SUPPRESSED = "suppressed"


#: States in which the alarm is hidden from the operator (it keeps following the condition).
HIDDEN = (AlarmState.SHELVED, AlarmState.SUPPRESSED)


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
    priority : {'high', 'medium', 'low'}
        The alarm's ISA-18.2 priority (default ``'low'``: a developing actuator fault
        leaves hours to days to respond, and is a maintenance task, which alarm
        rationalisation ranks low; see docs/monitoring.md). It is journaled with every
        state change and shown in the alarm list; it does not change how the alarm
        behaves.
    """

    on_count: int = 2
    on_window: int = 3
    off_delay: int = 3
    latching: bool = True
    chatter_count: int = 3
    chatter_span_s: float = 600.0
    max_shelve_s: float = 7 * 86400.0
    priority: str = "low"

    def __post_init__(self) -> None:
        o = "AlarmConfig"
        check_param(
            o, "priority", self.priority in PRIORITIES, "'high', 'medium' or 'low'", self.priority
        )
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
            check_param(o, name, positive_number(v), "a positive number of seconds", v)
        check_param(o, "latching", isinstance(self.latching, bool), "True or False", self.latching)


#: The ISA-18.2 priorities an alarm may have, highest first.
PRIORITIES = ("high", "medium", "low")


def _posint(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


def positive_number(v: object) -> bool:
    """Whether ``v`` is a finite positive int or float (not a bool)."""
    return is_finite_real(v) and v > 0  # type: ignore[operator]


def check_time(owner: str, t: object) -> None:
    """Raise unless ``t`` (the ``time`` of ``owner``) is a finite number of seconds."""
    check_param(
        owner,
        "time",
        is_finite_real(t),
        "a finite time in seconds",
        t,
    )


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
            from ..._errors import DataError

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
    priority : str
        The alarm's ISA-18.2 priority (:attr:`AlarmConfig.priority`).
    diagnosis : str
        On the transition that raises the alarm (to ``unacknowledged``), the diagnosis
        of the window that raised it in words, when the monitor made one; else empty.
    ranked : str
        With ``diagnosis``, its ranked hypotheses as JSON text (a list of ``{"fault",
        "score", "probability", "size", "unit", "interval", ...}``); else empty.
    condition, action : str
        On a raise (and a late ``diagnosed`` row), the valve's condition in words
        (``'friction rose from 5.0 % to about 10 % of stroke'``, ``'diagnosis coming'``)
        and the recommended action; else empty. ``cause`` keeps the detector's sentence.
    onset : float or None
        On a raise, the estimated onset of the fault, s.
    window_seq : int or None
        On a late diagnosis, the number of the window diagnosed.
    fault : str or None
        The diagnosis's top fault kind (``'friction'``, ..., ``'unknown'``).
    """

    time: float
    from_state: AlarmState
    to_state: AlarmState
    cause: str
    event: str
    by: str = ""
    priority: str = "low"
    diagnosis: str = ""
    ranked: str = ""
    condition: str = ""
    action: str = ""
    onset: float | None = None
    window_seq: int | None = None
    fault: str | None = None
