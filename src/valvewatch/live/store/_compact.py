"""Compaction of a store's window parts: a finished valve-day's parts into one file.

The monitor writes one Parquet part per valve at every commit, so a valve judged every
160 s leaves 540 small files a day. :func:`compact_day` merges the committed parts of
one valve and one UTC day into one part named after its first and last window number,
in three steps, each safe to be killed after:

1. the merged windows (committed only, each number once, in order) are written to a
   temporary file and synced;
2. it is renamed into place (atomic) and the folder synced: the day now holds the
   merged part and the old ones, which it contains; :func:`list_parts` lists only
   the merged one, and readers drop repeated numbers in any case, so they read every
   window once before, during and after;
3. the old parts are deleted and the folder synced.

A kill in step 1 leaves a temporary file (deleted by :meth:`Store.recover`, or
replaced by the next compaction); a kill between 2 and 3 leaves contained parts that
the next compaction of that day, or :meth:`Store.recover` at the monitor's start,
deletes. Only days before the current UTC day are compacted by default (the monitor
still writes to today), and only committed parts are read or deleted, so a part the
monitor writes meanwhile is never touched. One compaction runs at a time per store
(a lock file); the monitor compacts every finished day at start and at each UTC
day rollover, ``valvewatch history STORE --compact`` on demand.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ..._errors import DataError
from ._windows import WINDOW_SCHEMA, _publish_part, _write_table, raw_parts, valves_on_disk

__all__ = ["Compaction", "compact_day", "compaction_lock", "finished_days", "today_utc"]

_LOCK = ".compact.lock"


@dataclass(frozen=True)
class Compaction:
    """One valve-day compacted: parts merged into one, windows in it."""

    valve: str
    day: str
    parts: int
    windows: int
    path: Path


def today_utc(now: float) -> str:
    """The UTC day of Unix time ``now``, ``YYYY-MM-DD``."""
    return _dt.datetime.fromtimestamp(now, tz=_dt.UTC).date().isoformat()


@contextlib.contextmanager
def compaction_lock(store: Path, *, wait: bool = False) -> Iterator[bool]:
    """Hold the store's compaction lock; yields False (held by another) unless ``wait``."""
    fd = os.open(store / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except OSError:
            yield False
            return
        yield True
    finally:
        os.close(fd)


def finished_days(root: Path, valves: list[str] | None, before: str) -> list[tuple[str, str]]:
    """(valve, day) of the days before ``before`` that hold more than one part."""
    out = []
    for v in valves if valves is not None else valves_on_disk(root):
        for folder in sorted((root / f"valve={v}").glob("date=*")):
            day = folder.name[5:]
            if day < before and len(raw_parts(folder)) > 1:
                out.append((v, day))
    return out


def compact_day(
    root: Path,
    valve: str,
    day: str,
    committed: int,
    *,
    schema: pa.Schema = WINDOW_SCHEMA,
    _step: Callable[[str], None] | None = None,
) -> Compaction | None:
    """Merge the committed parts of ``valve`` on ``day`` into one (see the module).

    Parameters
    ----------
    root : Path
        The store's windows folder (or its traces folder, with their ``schema``).
    valve, day : str
        The valve and the UTC day (``YYYY-MM-DD``).
    committed : int
        The valve's last committed window number (parts starting above it are left).
    schema : pyarrow.Schema
        The parts' schema (default: the windows').

    Returns
    -------
    Compaction or None
        None when the day has at most one committed part (nothing to do). A merged
        part with leftovers of an interrupted compaction is merged again (to the same
        file) and the leftovers deleted.
    """
    folder = root / f"valve={valve}" / f"date={day}"
    parts = [p for p in raw_parts(folder) if p[1] <= committed]
    if len(parts) <= 1:
        return None
    try:
        table = pa.concat_tables([pq.read_table(p, schema=schema) for p, _, _ in parts])
    except (OSError, pa.ArrowException) as exc:
        raise DataError(f"cannot compact {folder}: {exc}") from None
    seq = table.column("seq").to_numpy()
    order = np.argsort(seq, kind="stable")
    s = seq[order]
    keep = order[(s <= committed) & np.r_[True, s[1:] != s[:-1]]]
    table = table.take(pa.array(keep))
    first, last = int(seq[keep].min()), int(seq[keep].max())
    name = f"part-{first:012d}-{last:012d}.parquet"
    final = folder / name
    tmp = folder / f".{name}.tmp"
    _write_table(table, tmp)
    if _step is not None:
        _step("written")
    _publish_part(tmp, final)
    if _step is not None:
        _step("renamed")
    for p, _, _ in parts:
        if p != final:
            p.unlink(missing_ok=True)
    _sync_folder(folder)
    return Compaction(valve, day, len(parts), int(keep.size), final)


def _sync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
