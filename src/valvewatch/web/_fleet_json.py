"""The body of ``GET /api/valves``, serialized once per change of the data.

A reader's fleet rows (:meth:`DataSource.fleet_rows`) stay the same list object while the
data version does not move. Each row is turned into JSON once, with its closing brace
left off; a request only appends the row's time since its last window (``age_s``, the
one field that depends on the clock). Turning 1000 rows into JSON is most of a warm fleet
request's cost; appending 1000 numbers is a small part of it.
"""

from __future__ import annotations

import json
import threading
from typing import Any

from ..report import dumps

__all__ = ["FleetJson"]


class FleetJson:
    """``{"now": T, "valves": [...]}`` of a reader, as :meth:`StoreReader.fleet` gives it.

    Parameters
    ----------
    source : DataSource
        The reader (its ``fleet_rows()``).
    """

    def __init__(self, source: Any) -> None:
        self.source = source
        self._lock = threading.Lock()
        self._rows: object = None
        self._parts: list[tuple[str, float | None]] = []

    def body(self, now: float) -> bytes:
        """The JSON text at time ``now`` (Unix s)."""
        rows = self.source.fleet_rows()
        with self._lock:
            if rows is not self._rows:
                self._parts = [
                    (dumps(r, indent=None)[:-1], None if r["last_window"] is None else
                     float(r["last_window"]["end_unix"]))
                    for r in rows
                ]  # fmt: skip
                self._rows = rows
            parts = self._parts
        # repr of a finite float is its JSON text, and much quicker than json.dumps
        valves = ", ".join([
            f'{head}, "age_s": {"null" if end is None else repr(max(0.0, now - end))}}}'
            for head, end in parts
        ])  # fmt: skip
        return f'{{"now": {json.dumps(now)}, "valves": [{valves}]}}'.encode()
