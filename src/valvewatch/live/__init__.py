"""Live monitoring: alarms (ISA-18.2), NE 107 status, the store, the simulated plant.

The alarm state machine, the NE 107 status, the store and the operator's actions need
only the core dependencies; the OPC UA parts (the simulated plant, the monitor and its
server, the live demo) import ``asyncua`` (the ``valvewatch[live]`` extra) only when
they are used.
"""

from ._actions import ACTIONS, ActionResult, apply_action
from ._alarm_states import PRIORITIES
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
from ._config import ConfigError, MonitorConfig, SourceConfig, ValveConfig, load_config
from ._diagnosis import WindowDiagnosis
from ._monitor import PendingWindow, ValveMonitor
from ._plant import PLANT_MODEL, PlantBlock, PlantFault, PlantSimulator, valve_names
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
from ._store import (
    SCHEMA_VERSION,
    WINDOW_COLUMNS,
    JournalEntry,
    Store,
    StoreTransaction,
    Trace,
    TraceRecord,
    ValveState,
    WindowRecord,
    check_valve_name,
    status_inputs_to_dict,
    to_datetime,
)
from ._times import parse_duration, parse_time
from ._traces import TRACES as TRACES_DIR
from ._windows import WINDOWS as WINDOWS_DIR
from ._windows import list_parts as list_window_parts

#: Names that need asyncua, imported on first use.
_LAZY = {
    "MonitorService": "._service",
    "MonitorServer": "._server",
    "MONITOR_NAMESPACE": "._server",
    "run_live_demo": "._live_demo",
    "SimPlantServer": "._simplant",
    "SIM_PLANT_NAMESPACE": "._simplant",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ACTIONS",
    "FLOOD_LIMIT",
    "FLOOD_SPAN_S",
    "MONITOR_NAMESPACE",
    "NE107",
    "PLANT_MODEL",
    "PRECEDENCE",
    "PRIORITIES",
    "SCHEMA_VERSION",
    "SIGNAL_PROBLEMS",
    "SIM_PLANT_NAMESPACE",
    "TRACES_DIR",
    "WINDOWS_DIR",
    "WINDOW_COLUMNS",
    "Acknowledge",
    "ActionResult",
    "AlarmConfig",
    "AlarmEvent",
    "AlarmState",
    "AlarmStatus",
    "ConfigError",
    "JournalEntry",
    "MonitorConfig",
    "MonitorServer",
    "MonitorService",
    "PendingWindow",
    "PlantBlock",
    "PlantFault",
    "PlantSimulator",
    "RemoveFromService",
    "ReturnToService",
    "Shelve",
    "SimPlantServer",
    "SourceConfig",
    "StatusResult",
    "Store",
    "StoreTransaction",
    "Tick",
    "Trace",
    "TraceRecord",
    "TrainingEnvelope",
    "Transition",
    "Unshelve",
    "ValveConfig",
    "ValveMonitor",
    "ValveState",
    "Window",
    "WindowDiagnosis",
    "WindowEvidence",
    "WindowRecord",
    "apply_action",
    "check_valve_name",
    "device_status",
    "flood_count",
    "initial_status",
    "list_window_parts",
    "load_config",
    "parse_duration",
    "parse_time",
    "run_live_demo",
    "status_inputs_to_dict",
    "step",
    "to_datetime",
    "training_envelope",
    "valve_names",
    "window_evidence",
]
