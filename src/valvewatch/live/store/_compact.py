"""Compaction of a store's window parts: a finished valve-day's parts into one file.

The monitor writes one Parquet part per valve at every commit, so a valve judged every
160 s leaves 540 small files a day. :func:`compact_day` merges the recorded parts of
one valve and one UTC day (those of the store's catalogue, :mod:`._parts`) into one
part named after its first and last window number, in four steps, each safe to be
killed after:

1. the merged windows (committed only, each number once, in order) are written to a
   temporary file (named with the store's identity) and synced;
2. it is renamed into place (atomic) and the folder synced: the day holds the merged
   part, not yet recorded, beside the recorded old ones (readers read those);
3. one SQLite transaction records the merged part and forgets the old ones (readers
   now read the merged one);
4. the old parts are deleted and the folder synced.

A kill in step 1 or 2 leaves a file the store wrote and never recorded, a kill between
3 and 4 old parts no longer recorded: :meth:`Store.recover` at the monitor's start
deletes them (it tells them by the store's identity in their name or metadata; a file
the store did not write is never deleted), and the readers, who read only recorded
parts, read every window once at any moment. Only days before the current UTC day are
compacted by default (the monitor still writes to today). One compaction runs at a
time per store (a lock file, also held by :meth:`Store.recover`); the monitor compacts
every finished day at start and at each UTC day rollover, ``valvewatch history STORE
--compact`` on demand.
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
from ._parts import Part, temp_name
from ._windows import (
    WINDOW_SCHEMA,
    _publish_part,
    _write_table,
    raw_parts,
    tag_table,
    valves_on_disk,
)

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
    parts: list[Part],
    *,
    record: Callable[[Path, list[Path]], None],
    schema: pa.Schema = WINDOW_SCHEMA,
    sid: str | None = None,
    _step: Callable[[str], None] | None = None,
) -> Compaction | None:
    """Merge the recorded parts of ``valve`` on ``day`` into one (see the module).

    Parameters
    ----------
    root : Path
        The store's windows folder (or its traces folder, with their ``schema``).
    valve, day : str
        The valve and the UTC day (``YYYY-MM-DD``).
    committed : int
        The valve's last committed window number (windows above it are left out).
    parts : list of Part
        The day's recorded parts (the store's catalogue).
    record : callable
        ``record(merged, old)``: record the merged part and forget the old ones, in one
        transaction (step 3); the old files are deleted after it.
    schema : pyarrow.Schema
        The parts' schema (default: the windows').
    sid : str, optional
        The store's identity, written into the merged part.

    Returns
    -------
    Compaction or None
        None when the day has at most one recorded part (nothing to do).
    """
    folder = root / f"valve={valve}" / f"date={day}"
    parts = [p for p in parts if p.first <= committed]
    if len(parts) <= 1:
        return None
    try:
        table = pa.concat_tables([pq.read_table(p.path, schema=schema) for p in parts])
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
    tmp = folder / temp_name(name, sid)
    _write_table(tag_table(table, sid, final.relative_to(root)), tmp)
    if _step is not None:
        _step("written")
    old = [p.path for p in parts if p.path != final]
    _publish_part(tmp, final)
    if _step is not None:
        _step("renamed")
    record(final, old)
    if _step is not None:
        _step("recorded")
    for p in old:
        p.unlink(missing_ok=True)
    _sync_folder(folder)
    return Compaction(valve, day, len(parts), int(keep.size), final)


def _sync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
