"""The events an alarm is stepped with: window verdicts, operator actions, time passing."""

from __future__ import annotations

from dataclasses import dataclass

from ..._validation import check_param
from ._states import check_time, positive_number

__all__ = [
    "Acknowledge",
    "AlarmEvent",
    "RemoveFromService",
    "ReturnToService",
    "Shelve",
    "Tick",
    "Unshelve",
    "Window",
]


@dataclass(frozen=True)
class Window:
    """A window verdict of the detector: ``faulty`` or not, at ``time`` (its end), s."""

    time: float
    faulty: bool

    def __post_init__(self) -> None:
        check_time("Window", self.time)


@dataclass(frozen=True)
class Acknowledge:
    """The operator acknowledges (or, for a latched alarm, resets) the alarm."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        check_time("Acknowledge", self.time)


@dataclass(frozen=True)
class Shelve:
    """The operator shelves the alarm for ``duration_s`` seconds."""

    time: float
    duration_s: float
    by: str = ""

    def __post_init__(self) -> None:
        check_time("Shelve", self.time)
        check_param(
            "Shelve",
            "duration_s",
            positive_number(self.duration_s),
            "a positive number",
            self.duration_s,
        )


@dataclass(frozen=True)
class Unshelve:
    """The operator takes the alarm off the shelf before it expires."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        check_time("Unshelve", self.time)


@dataclass(frozen=True)
class RemoveFromService:
    """The alarm is taken out of service (suppressed), e.g. for maintenance."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        check_time("RemoveFromService", self.time)


@dataclass(frozen=True)
class ReturnToService:
    """The alarm is returned to service."""

    time: float
    by: str = ""

    def __post_init__(self) -> None:
        check_time("ReturnToService", self.time)


@dataclass(frozen=True)
class Tick:
    """Time passes with no verdict (lets a shelf expire on time)."""

    time: float

    def __post_init__(self) -> None:
        check_time("Tick", self.time)


AlarmEvent = Window | Acknowledge | Shelve | Unshelve | RemoveFromService | ReturnToService | Tick
