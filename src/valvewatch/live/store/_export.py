"""An alarm as a maintenance system takes it: one flat notification, as JSON or CSV.

:func:`notification` makes one alarm of :meth:`Store.alarms` a flat record of
:data:`NOTIFICATION_FIELDS` (documented in docs/monitoring.md, "Alarm notifications"),
the same for ``valvewatch alarms export`` and the monitor's webhook; :func:`export_text`
writes a list of them as JSON (``{"alarms": [...]}``) or CSV (a header, one row each).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Mapping
from typing import Any

from ..alarms import AlarmStatus, Transition
from ._records import JournalEntry, to_datetime

__all__ = [
    "EXPORT_FORMATS",
    "NOTIFICATION_FIELDS",
    "export_text",
    "notification",
    "transition_notification",
]

#: The fields of a notification, in order (the CSV's columns).
NOTIFICATION_FIELDS = (
    "valve",
    "state",
    "priority",
    "raised_at",
    "onset",
    "cause",
    "action",
    "detail",
    "diagnosis",
    "fault",
    "size",
    "unit",
    "status",
    "acknowledged",
    "shelved_until",
    "last_change",
)
#: The formats :func:`export_text` writes.
EXPORT_FORMATS = ("json", "csv")


def notification(alarm: Mapping[str, Any]) -> dict[str, Any]:
    """The flat notification of one alarm as :meth:`Store.alarms` gives it.

    ``fault``, ``size`` and ``unit`` are the diagnosis's top hypothesis (None without
    one); every other field is the alarm's own.
    """
    ranked = alarm.get("ranked") or [{}]
    top = ranked[0] if isinstance(ranked[0], Mapping) else {}
    out = {k: alarm.get(k) for k in NOTIFICATION_FIELDS}
    out["fault"], out["size"], out["unit"] = top.get("fault"), top.get("size"), top.get("unit")
    return out


def transition_notification(
    valve: str, t: Transition, alarm: AlarmStatus, status: str
) -> dict[str, Any]:
    """The webhook's notification of a raise or a late diagnosis ``t`` (a journal row)
    of ``valve``, whose alarm is now ``alarm`` and NE 107 status ``status`` (its key):
    ``event`` (``'raised'`` or ``'diagnosed'``) and ``time`` (of ``t``), then the fields
    of :func:`notification`."""
    a = {
        "valve": valve,
        "state": t.to_state.value,
        "priority": t.priority,
        "raised_at": to_datetime(alarm.raised_at),
        "onset": to_datetime(t.onset),
        "cause": t.condition or t.cause,
        "action": t.action or None,
        "detail": t.cause,
        "diagnosis": t.diagnosis or None,
        "ranked": JournalEntry.parse_ranked(t.ranked),
        "status": status,
        "acknowledged": alarm.acknowledged,
        "shelved_until": to_datetime(alarm.shelved_until),
        "last_change": to_datetime(t.time),
    }
    event = "raised" if t.from_state is not t.to_state else "diagnosed"
    return {"event": event, "time": to_datetime(t.time), **notification(a)}


def export_text(alarms: Iterable[Mapping[str, Any]], fmt: str) -> str:
    """The notifications of ``alarms`` as ``fmt`` ('json' or 'csv') text."""
    rows = [notification(a) for a in alarms]
    if fmt == "json":
        return json.dumps({"alarms": rows}, indent=2) + "\n"
    if fmt != "csv":
        raise ValueError(f"fmt must be one of {EXPORT_FORMATS}, got {fmt!r}")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=NOTIFICATION_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if v is None else v for k, v in r.items()})
    return buf.getvalue()
