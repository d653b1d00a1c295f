"""The per-valve alarm of ISA-18.2 / IEC 62682: states, events and the pure transition.

``_states`` holds the states, the configuration and the remembered status, ``_events``
what an alarm is stepped with (window verdicts, operator actions, time passing), and
``_alarm`` the transition ``step(status, event) -> (status, transitions)``.
"""

from ._alarm import (
    FLOOD_LIMIT,
    FLOOD_SPAN_S,
    Acknowledge,
    AlarmConfig,
    AlarmEvent,
    AlarmState,
    AlarmStatus,
    RemoveFromService,
    ReturnToService,
    Shelve,
    Tick,
    Transition,
    Unshelve,
    Window,
    flood_count,
    initial_status,
    step,
)
from ._onset import ScoredWindow, estimate_onset
from ._states import PRIORITIES

__all__ = [
    "FLOOD_LIMIT",
    "FLOOD_SPAN_S",
    "PRIORITIES",
    "Acknowledge",
    "AlarmConfig",
    "AlarmEvent",
    "AlarmState",
    "AlarmStatus",
    "RemoveFromService",
    "ReturnToService",
    "ScoredWindow",
    "Shelve",
    "Tick",
    "Transition",
    "Unshelve",
    "Window",
    "estimate_onset",
    "flood_count",
    "initial_status",
    "step",
]
