"""The catalogue of a store's Parquet parts: which files the store wrote, in SQLite.

A window (or trace) part is the store's only when its row is in the ``part`` table,
written in the same transaction as the valve's new window number
(:meth:`Store.transaction`), or by the compaction that merged it. Readers take the
parts the table lists, and nothing else: a file dropped into a valve's folder, even one
named like a part (``part-000000000001-000000000999.parquet``), a foreign Parquet file,
or a part whose size is no longer what was written, is never read.

Every file the store writes also carries the store's identity (``meta.store_id``, a
random hex text) in its Parquet metadata (a part) or its name (a temporary file), so
that at the monitor's start (:func:`leftovers`) a part it wrote whose transaction never
committed (a kill between the rename and the commit, or during a compaction) is told
from a file it did not write: the first is deleted, the second left as it is and named
in the log, never deleted.

A store written before the table existed has its parts adopted when a monitor (or any
writer) first opens it: those the old rules read (committed numbers, no part holding
another's), recorded with their sizes; whatever else lies there is left alone and
named in the log.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import secrets
import sqlite3
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pyarrow.parquet as pq

from ..._errors import DataError

__all__ = [
    "PART_TABLE",
    "PLACE_TAG",
    "STORE_TAG",
    "Part",
    "adopt_parts",
    "check_sizes",
    "has_part_table",
    "leftovers",
    "open_catalogue",
    "record_parts",
    "remove_leftovers",
    "select_parts",
    "store_id",
    "temp_name",
    "unrecord_parts",
]

logger = logging.getLogger(__name__)

#: The key of the store's identity in a part's Parquet metadata, and of the part's own
#: place in it (``valve=V001/date=2026-12-15/part-...parquet``): a copy of a part under
#: another name or in another folder is not the store's.
STORE_TAG = b"valvewatch.store"
PLACE_TAG = b"valvewatch.part"

PART_TABLE = """
CREATE TABLE IF NOT EXISTS part (
    folder TEXT NOT NULL,
    valve TEXT NOT NULL,
    path TEXT NOT NULL,
    first INTEGER NOT NULL,
    last INTEGER NOT NULL,
    bytes INTEGER NOT NULL,
    PRIMARY KEY (folder, path)
);
CREATE INDEX IF NOT EXISTS part_valve ON part (folder, valve, first);
"""

_PART_RE = re.compile(r"^part-(\d{12})-(\d{12})\.parquet$")


@dataclass(frozen=True)
class Part:
    """One recorded part: its file, the window numbers it holds, and its size."""

    path: Path
    first: int
    last: int
    bytes: int

    @property
    def day(self) -> str:
        """The UTC day of its folder, ``YYYY-MM-DD``."""
        return self.path.parent.name[5:]


def has_part_table(con: sqlite3.Connection) -> bool:
    """Whether the store's database has the ``part`` table (a store written before it
    existed has none until a writer opens it)."""
    row = con.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'part'")
    return row.fetchone() is not None


def store_id(con: sqlite3.Connection, *, create: bool) -> str | None:
    """The store's identity (``meta.store_id``), made now with ``create`` if it has none."""
    row = con.execute("SELECT value FROM meta WHERE key = 'store_id'").fetchone()
    if row is not None:
        return str(row[0])
    if not create:
        return None
    con.execute("INSERT OR IGNORE INTO meta VALUES ('store_id', ?)", (secrets.token_hex(8),))
    return str(con.execute("SELECT value FROM meta WHERE key = 'store_id'").fetchone()[0])


def _rel(root: Path, path: Path) -> str:
    return path.relative_to(root).as_posix()


def record_parts(con: sqlite3.Connection, root: Path, valve: str, paths: Iterable[Path]) -> None:
    """Record written parts of ``valve`` under ``root`` (inside the caller's transaction)."""
    rows = []
    for p in paths:
        m = _PART_RE.match(p.name)
        assert m is not None, p
        rows.append((root.name, valve, _rel(root, p), int(m[1]), int(m[2]), os.stat(p).st_size))
    con.executemany("INSERT OR REPLACE INTO part VALUES (?, ?, ?, ?, ?, ?)", rows)


def unrecord_parts(con: sqlite3.Connection, root: Path, paths: Iterable[Path]) -> None:
    """Forget parts (merged into another by a compaction; inside the caller's transaction)."""
    con.executemany(
        "DELETE FROM part WHERE folder = ? AND path = ?",
        [(root.name, _rel(root, p)) for p in paths],
    )


def select_parts(con: sqlite3.Connection, root: Path, valve: str) -> list[Part]:
    """The recorded parts of ``valve`` under ``root``, by first window number."""
    rows = con.execute(
        "SELECT path, first, last, bytes FROM part WHERE folder = ? AND valve = ? "
        "ORDER BY first, last DESC",
        (root.name, valve),
    )
    return [Part(root / path, int(a), int(b), int(n)) for path, a, b, n in rows]


def _part_files(root: Path) -> list[Path]:
    """Every file named like a part in ``root``'s valve-day folders."""
    if not root.is_dir():
        return []
    return sorted(p for p in root.glob("valve=*/date=*/part-*.parquet") if _PART_RE.match(p.name))


def adopt_parts(con: sqlite3.Connection, root: Path, committed: dict[str, int]) -> list[Path]:
    """Record the parts of a store written before the table existed, by the old rules:
    numbers within the valve's committed ones, none held by another part. Returns them."""
    by_valve: dict[str, list[tuple[Path, int, int]]] = {}
    for p in _part_files(root):
        valve = p.parent.parent.name[6:]
        m = _PART_RE.match(p.name)
        assert m is not None
        first, last = int(m[1]), int(m[2])
        if valve in committed and 1 <= first <= last <= committed[valve]:
            by_valve.setdefault(valve, []).append((p, first, last))
    adopted = []
    for valve, parts in by_valve.items():
        top = 0
        for p, _first, last in sorted(parts, key=lambda x: (x[1], -x[2])):
            if last > top:  # not held by a part listed before it
                adopted.append(p)
                top = last
                record_parts(con, root, valve, [p])
    return adopted


def _tagged(path: Path, root: Path, sid: str) -> bool:
    """Whether the Parquet file ``path`` carries store ``sid``'s identity and its own place
    under ``root`` (never raises)."""
    try:
        meta = pq.read_schema(path).metadata or {}
    except Exception:  # not Parquet, truncated, unreadable: not ours to judge
        return False
    return meta.get(STORE_TAG) == sid.encode() and meta.get(PLACE_TAG) == _rel(root, path).encode()


def leftovers(
    con: sqlite3.Connection, root: Path, sid: str
) -> tuple[list[Path], list[Path], list[Part]]:
    """What lies under ``root`` besides the recorded parts.

    Returns the files this store wrote and never recorded (a part whose transaction or
    compaction did not commit, a temporary file), which may be deleted; the files it did
    not write (named like a part or a temporary, or anything else in a valve-day
    folder), to be left alone; and the recorded parts whose file is missing or has
    another size.
    """
    rows = con.execute("SELECT path, valve, first, last, bytes FROM part WHERE folder = ?",
                       (root.name,)).fetchall()  # fmt: skip
    recorded = {path: Part(root / path, int(a), int(b), int(n)) for path, _v, a, b, n in rows}
    ours: list[Path] = []
    foreign: list[Path] = []
    if root.is_dir():
        for p in sorted(root.glob("valve=*/date=*/*")):
            if not p.is_file() or _rel(root, p) in recorded:
                continue
            mine = p.name.endswith(f".{sid}.tmp") or (
                _PART_RE.match(p.name) and _tagged(p, root, sid)
            )
            (ours if mine else foreign).append(p)
    damaged = []
    for part in recorded.values():
        try:
            size = os.stat(part.path).st_size
        except OSError:
            size = -1
        if size != part.bytes:
            damaged.append(part)
    return ours, foreign, damaged


def temp_name(name: str, sid: str | None) -> str:
    """The temporary name a part ``name`` is written under before its rename."""
    return f".{name}.{sid}.tmp" if sid else f".{name}.tmp"


def check_sizes(parts: Sequence[Part], where: Path) -> list[Part]:
    """``parts`` whose file still has the size recorded; the others named in the log."""
    out = []
    for part in parts:
        try:
            size = os.stat(part.path).st_size
        except FileNotFoundError:
            raise  # deleted by a compaction since the listing: the caller lists again
        if size == part.bytes:
            out.append(part)
        else:
            logger.warning(
                "store %s: %s has %d bytes, not the %d written: not read",
                where,
                part.path,
                size,
                part.bytes,
            )
    return out


def open_catalogue(con: sqlite3.Connection, path: Path, *, writable: bool) -> str | None:
    """The identity of the store at ``path``, with its catalogue made (and the parts of a
    store written before it adopted) when it may be written; None for an old store that
    cannot be."""
    try:
        if has_part_table(con) and (sid := store_id(con, create=False)) is not None:
            return sid
        if not writable:
            return None
        con.execute("BEGIN IMMEDIATE")
        try:
            new = not has_part_table(con)
            if new:  # not executescript: it would commit the transaction begun
                for statement in PART_TABLE.split(";"):
                    if statement.strip():
                        con.execute(statement)
            sid = store_id(con, create=True)
            if new:
                rows = con.execute("SELECT valve, window_seq FROM valve").fetchall()
                committed = {str(v): int(n) for v, n in rows}
                for root in (path / "windows", path / "traces"):
                    adopted = adopt_parts(con, root, committed)
                    if adopted:
                        logger.info("store %s: %d %s parts catalogued", path, len(adopted),
                                    root.name)  # fmt: skip
            con.execute("COMMIT")
        except BaseException:
            with contextlib.suppress(sqlite3.Error):
                con.execute("ROLLBACK")
            raise
        return sid
    except sqlite3.Error as exc:
        raise DataError(f"store {path} cannot be used ({exc})") from None


def remove_leftovers(
    con: sqlite3.Connection, path: Path, folders: Sequence[str], sid: str
) -> list[Path]:
    """Delete what :func:`leftovers` finds the store wrote and never recorded under each
    of ``folders``; name in the log what it did not write, and damaged parts."""
    removed: list[Path] = []
    for folder in folders:
        ours, foreign, damaged = leftovers(con, path / folder, sid)
        for p in ours:
            p.unlink(missing_ok=True)
            removed.append(p)
            logger.warning("store %s: removed uncommitted %s", path, p.name)
        for p in foreign:
            logger.warning(
                "store %s: %s was not written by this store: left as it is, never read", path, p
            )
        for part in damaged:
            logger.warning(
                "store %s: %s is missing or not the size written: not read", path, part.path
            )
    return removed
