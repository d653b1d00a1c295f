"""Live monitoring: alarms (ISA-18.2), NE 107 status, the store, the simulated plant.

The alarm state machine, the NE 107 status and the store need only the core
dependencies; the OPC UA parts (the simulated plant, the monitor) import ``asyncua``
(the ``valvewatch[live]`` extra) only when they are used.
"""

from ._alarms import (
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
from ._status import (
    NE107,
    PRECEDENCE,
    SIGNAL_PROBLEMS,
    StatusResult,
    TrainingEnvelope,
    WindowEvidence,
    device_status,
    training_envelope,
    window_evidence,
)

__all__ = [
    "FLOOD_LIMIT",
    "FLOOD_SPAN_S",
    "NE107",
    "PRECEDENCE",
    "SIGNAL_PROBLEMS",
    "Acknowledge",
    "AlarmConfig",
    "AlarmEvent",
    "AlarmState",
    "AlarmStatus",
    "RemoveFromService",
    "ReturnToService",
    "Shelve",
    "StatusResult",
    "Tick",
    "TrainingEnvelope",
    "Transition",
    "Unshelve",
    "Window",
    "WindowEvidence",
    "device_status",
    "flood_count",
    "initial_status",
    "step",
    "training_envelope",
    "window_evidence",
]
