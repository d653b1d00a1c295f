"""The monitor's store: the alarm journal and resumable state in SQLite, window verdicts
and position traces in Parquet.

``_store`` is the :class:`Store` and its transactions; ``_records`` the values it keeps;
``_journal`` the SQLite schema and rows; ``_windows`` and ``_traces`` the Parquet parts,
one valve and one UTC day each; ``_parts`` the catalogue of the parts the store wrote
(nothing else is read or deleted); ``_compact`` the compaction of a finished day's parts;
``_writer`` the commits on a thread of their own; ``_actions`` the operators' actions on
a stored alarm (``alarms ack`` and the dashboard).
"""

from ._actions import ACTIONS, ActionResult, apply_action, apply_and_read
from ._export import (
    EXPORT_FORMATS,
    NOTIFICATION_FIELDS,
    export_text,
    notification,
    transition_notification,
)
from ._journal import DIAGNOSED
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
from ._traces import TRACES
from ._windows import WINDOWS, list_parts
from ._writer import DayCompactor, StoreWriteError, StoreWriter

__all__ = [
    "ACTIONS",
    "DIAGNOSED",
    "EXPORT_FORMATS",
    "NOTIFICATION_FIELDS",
    "SCHEMA_VERSION",
    "TRACES",
    "WINDOWS",
    "WINDOW_COLUMNS",
    "ActionResult",
    "DayCompactor",
    "JournalEntry",
    "Store",
    "StoreTransaction",
    "StoreWriteError",
    "StoreWriter",
    "Trace",
    "TraceRecord",
    "ValveState",
    "WindowRecord",
    "apply_action",
    "apply_and_read",
    "check_valve_name",
    "export_text",
    "list_parts",
    "notification",
    "status_inputs_to_dict",
    "to_datetime",
    "transition_notification",
]
