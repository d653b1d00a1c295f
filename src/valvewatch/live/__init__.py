"""Live monitoring: alarms (ISA-18.2), NE 107 status, the store, the simulated plant.

One folder per concept: ``alarms/`` (the ISA-18.2 alarm), ``store/`` (SQLite journal and
Parquet windows), ``config/`` (the monitor's TOML file), ``monitor/`` (one valve's
monitor, without I/O), ``opcua/`` (the monitor service, its server and the sim-plant
server); beside them ``_status`` (NE 107 status of a valve), ``_plant`` (the simulated
plant's valves), ``_times`` (durations and points in time) and ``_live_demo``.

The alarm state machine, the NE 107 status, the store and the operator's actions need
only the core dependencies; the OPC UA parts (the simulated plant, the monitor and its
server, the live demo) import ``asyncua`` (the ``valvewatch[live]`` extra) only when
they are used.
"""

from typing import TYPE_CHECKING, Any

from ..ne107 import NE107
from ._plant import PLANT_MODEL, PlantBlock, PlantFault, PlantSimulator, valve_names
from ._status import (
    PRECEDENCE,
    SIGNAL_PROBLEMS,
    StatusResult,
    TrainingEnvelope,
    WindowEvidence,
    device_status,
    training_envelope,
    window_evidence,
)
from ._times import parse_duration, parse_time
from .alarms import (
    FLOOD_LIMIT,
    FLOOD_SPAN_S,
    PRIORITIES,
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
from .config import ConfigError, MonitorConfig, SourceConfig, ValveConfig, load_config
from .monitor import PendingWindow, ValveMonitor, WindowDiagnosis
from .store import (
    ACTIONS,
    EXPORT_FORMATS,
    SCHEMA_VERSION,
    WINDOW_COLUMNS,
    ActionResult,
    JournalEntry,
    Store,
    StoreTransaction,
    Trace,
    TraceRecord,
    ValveState,
    WindowRecord,
    apply_action,
    check_valve_name,
    export_text,
    status_inputs_to_dict,
    to_datetime,
)
from .store import TRACES as TRACES_DIR
from .store import WINDOWS as WINDOWS_DIR
from .store import list_parts as list_window_parts

if TYPE_CHECKING:
    from ._live_demo import run_live_demo
    from .opcua import (
        MONITOR_NAMESPACE,
        SIM_PLANT_NAMESPACE,
        MonitorServer,
        MonitorService,
        SimPlantServer,
    )

#: Names that need asyncua, imported on first use.
_LAZY = {
    "MonitorService": ".opcua",
    "MonitorServer": ".opcua",
    "MONITOR_NAMESPACE": ".opcua",
    "run_live_demo": "._live_demo",
    "SimPlantServer": ".opcua",
    "SIM_PLANT_NAMESPACE": ".opcua",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ACTIONS",
    "EXPORT_FORMATS",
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
    "export_text",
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
