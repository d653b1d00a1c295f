"""The store's SQLite database: schema, the valves' state rows and the alarm journal.

``STORE/journal.sqlite`` (WAL mode, synchronous FULL) has tables ``meta`` (the schema
version), ``valve`` (one row per valve, :class:`ValveState`) and ``journal`` (one row
per alarm state change or noted event, :class:`JournalEntry`). The functions here take
an open connection; transactions are the caller's (:meth:`Store.transaction`).

The journal's columns ``priority``, ``diagnosis`` and ``ranked`` (the alarm's ISA-18.2
priority, and on a raise the diagnosis in words and its ranked hypotheses as JSON), and
``condition``, ``action``, ``onset``, ``window_seq`` and ``fault`` (the valve's condition in
words, the recommended action, the estimated onset, Unix s, the window diagnosed and its
top fault kind) came after the first stores were written: :func:`open_database` adds
them to an older store it can write (``ALTER TABLE ... ADD COLUMN``, NULL in the old
rows), and a store it cannot write reads with them NULL. The schema version stays 1:
the change only adds.
"""

from __future__ import annotations

import json
import os
import sqlite3
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path

from ..._errors import DataError
from ...ne107 import NE107
from ..alarms import AlarmConfig, AlarmStatus, Transition
from ._records import JournalEntry, ValveState

__all__ = [
    "DB",
    "DIAGNOSED",
    "SCHEMA_VERSION",
    "committed_seq",
    "insert_journal",
    "last_change",
    "last_raise",
    "late_diagnoses",
    "open_database",
    "read_state",
    "select_journal",
    "transition_row",
    "write_state",
]

SCHEMA_VERSION = 1
#: The database's file name in a store directory.
DB = "journal.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS valve (
    valve TEXT PRIMARY KEY,
    window_seq INTEGER NOT NULL,
    last_sample_time REAL,
    detector_state TEXT,
    alarm_status TEXT NOT NULL,
    alarm_config TEXT NOT NULL,
    ne107 INTEGER NOT NULL,
    ne107_reasons TEXT NOT NULL,
    status_inputs TEXT,
    updated_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS journal (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    valve TEXT NOT NULL,
    time REAL NOT NULL,
    event TEXT NOT NULL,
    from_state TEXT NOT NULL,
    to_state TEXT NOT NULL,
    cause TEXT NOT NULL,
    by TEXT NOT NULL,
    priority TEXT,
    diagnosis TEXT,
    ranked TEXT,
    condition TEXT,
    action TEXT,
    onset REAL,
    window_seq INTEGER,
    fault TEXT
);
CREATE INDEX IF NOT EXISTS journal_valve_time ON journal (valve, time);
"""


def open_database(path: Path, create: bool, *, check: bool = False) -> sqlite3.Connection:
    """Connect to the database of the store directory ``path`` and check its version.

    With ``create``, a missing directory and its tables are created; otherwise a
    missing or foreign directory is a :class:`DataError`. With ``check`` (the monitor,
    before it writes), SQLite's ``quick_check`` must find the database whole: a
    truncated or damaged file is a :class:`DataError` naming the store.
    """
    db = path / DB
    if db.is_symlink() or (db.exists() and not db.is_file()):
        raise DataError(f"{path} is not a valvewatch store ({DB} is not a regular file)")
    if create and (not db.is_file() or db.stat().st_size == 0) and _holds_parts(path):
        # a new database beside an earlier one's parts would write its own parts under
        # their names: the history they hold would be replaced
        what = "is empty" if db.is_file() else "is missing"
        raise DataError(
            f"store {path} holds window or trace parts but its database {DB} {what}; "
            "restore it from a backup, or move the store away and start a new one"
        )
    if not db.is_file():
        if not create:
            what = "does not exist" if not path.exists() else "has no " + DB
            raise DataError(f"{path} is not a valvewatch store ({what})")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise DataError(f"cannot create store {path}: {exc.strerror}") from None
    try:
        try:
            # the real path: SQLite cannot open a database named through '..' after '~'
            con = sqlite3.connect(os.path.realpath(db), timeout=10.0, isolation_level=None)
            con.execute("PRAGMA journal_mode=WAL")
            con.execute("PRAGMA synchronous=FULL")
        except sqlite3.OperationalError:
            if create or check or os.access(path, os.W_OK):
                raise
            # a store on a read-only medium (a copy, a read-only mount): nothing can
            # write to it, so it is read as it is, without WAL's shared-memory file
            con = sqlite3.connect(f"{db.resolve().as_uri()}?immutable=1", uri=True,
                                  isolation_level=None)  # fmt: skip
        if create:
            con.executescript(_SCHEMA)
            con.execute(
                "INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                (str(SCHEMA_VERSION),),
            )
        row = con.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        if row is not None and row[0] == str(SCHEMA_VERSION):
            _add_journal_columns(con)
        if check:
            found = con.execute("PRAGMA quick_check(1)").fetchone()[0]
            if found != "ok":
                con.close()
                raise DataError(
                    f"store {path}: its database {DB} is damaged ({found}); restore it from a "
                    "backup, or move the store away and start a new one"
                )
    except sqlite3.Error as exc:
        if (
            (create or check)
            and db.is_file()
            and not (os.access(path, os.W_OK) and os.access(db, os.W_OK))
        ):
            raise DataError(
                f"store {path} cannot be written (it or its {DB} is read-only); the monitor "
                "needs a store it can write: give it write access, or another [store] path"
            ) from None
        raise DataError(f"{path} is not a valvewatch store ({exc})") from None
    if row is None or row[0] != str(SCHEMA_VERSION):
        got = None if row is None else row[0]
        raise DataError(
            f"store {path} has schema version {got}; this valvewatch reads version {SCHEMA_VERSION}"
        )
    return con


def _holds_parts(path: Path) -> bool:
    """Whether the store folder ``path`` holds any file under ``windows/`` or ``traces/``."""
    roots = (path / "windows", path / "traces")  # _windows.WINDOWS, _traces.TRACES
    return any(p.is_file() for root in roots if root.is_dir() for p in root.rglob("*"))


#: Journal columns added after schema version 1 was first written (NULL in old rows),
#: with their SQL types.
JOURNAL_TYPES = {
    "priority": "TEXT",
    "diagnosis": "TEXT",
    "ranked": "TEXT",
    "condition": "TEXT",
    "action": "TEXT",
    "onset": "REAL",
    "window_seq": "INTEGER",
    "fault": "TEXT",
}
JOURNAL_EXTRA = tuple(JOURNAL_TYPES)


def _journal_columns(con: sqlite3.Connection) -> set[str]:
    return {r[1] for r in con.execute("PRAGMA table_info(journal)")}


def _add_journal_columns(con: sqlite3.Connection) -> None:
    """Add the :data:`JOURNAL_EXTRA` columns an older store lacks (when it can be written)."""
    have = _journal_columns(con)
    for c in JOURNAL_EXTRA:
        if c not in have:
            try:
                con.execute(f"ALTER TABLE journal ADD COLUMN {c} {JOURNAL_TYPES[c]}")
            except sqlite3.OperationalError:  # read-only: read them as NULL
                return


def write_state(con: sqlite3.Connection, s: ValveState) -> None:
    """Insert or replace the valve's row."""
    con.execute(
        "INSERT OR REPLACE INTO valve (valve, window_seq, last_sample_time, "
        "detector_state, alarm_status, alarm_config, ne107, ne107_reasons, status_inputs, "
        "updated_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        (
            s.valve,
            s.window_seq,
            s.last_sample_time,
            None if s.detector is None else json.dumps(s.detector),
            json.dumps(s.alarm.to_dict()),
            json.dumps(asdict(s.alarm_config)),
            int(s.status),
            json.dumps(list(s.reasons)),
            None if s.status_inputs is None else json.dumps(s.status_inputs),
            s.updated_at,
        ),
    )


def read_state(con: sqlite3.Connection, valve: str, path: Path) -> ValveState | None:
    """The valve's row, or None; a malformed row is a :class:`DataError` naming ``path``."""
    row = con.execute(
        "SELECT window_seq, last_sample_time, detector_state, alarm_status, alarm_config, "
        "ne107, ne107_reasons, status_inputs, updated_at FROM valve WHERE valve = ?",
        (valve,),
    ).fetchone()
    if row is None:
        return None
    try:
        return ValveState(
            valve=valve,
            window_seq=int(row[0]),
            last_sample_time=row[1],
            detector=None if row[2] is None else json.loads(row[2]),
            alarm=AlarmStatus.from_dict(json.loads(row[3])),
            alarm_config=AlarmConfig(**json.loads(row[4])),
            status=NE107(int(row[5])),
            reasons=tuple(json.loads(row[6])),
            status_inputs=None if row[7] is None else json.loads(row[7]),
            updated_at=float(row[8]),
        )
    except (ValueError, TypeError) as exc:
        raise DataError(f"store {path}: valve {valve!r} has a malformed row: {exc}") from None


def committed_seq(con: sqlite3.Connection, valve: str) -> int:
    """The number of the valve's last committed window (0: none, or no such valve)."""
    row = con.execute("SELECT window_seq FROM valve WHERE valve = ?", (valve,)).fetchone()
    return 0 if row is None else int(row[0])


def insert_journal(con: sqlite3.Connection, valve: str, rows: Iterable[tuple[object, ...]]) -> None:
    """Add journal rows of ``valve``: (time, event, from state, to state, cause, by), and
    optionally the :data:`JOURNAL_EXTRA` columns after them (NULL when left out)."""
    n = 6 + len(JOURNAL_EXTRA)
    cols = ", ".join(JOURNAL_EXTRA)
    con.executemany(
        f"INSERT INTO journal (valve, time, event, from_state, to_state, cause, by, {cols}) "
        f"VALUES (?{', ?' * n})",
        [(valve, *row, *(None,) * (n - len(row))) for row in rows],
    )


def transition_row(t: Transition) -> tuple[object, ...]:
    """The journal row of an alarm state change (or a late diagnosis), for
    :func:`insert_journal`."""
    f, to = t.from_state.value, t.to_state.value
    extra = (t.priority, t.diagnosis or None, t.ranked or None, t.condition or None)
    more = (t.action or None, t.onset, t.window_seq, t.fault)
    return (t.time, t.event, f, to, t.cause, t.by, *extra, *more)


def select_journal(
    con: sqlite3.Connection, valve: str | None = None, since: float | None = None
) -> list[JournalEntry]:
    """Journal rows, oldest first, optionally of one (checked) valve and from a time."""
    have = _journal_columns(con)
    extra = ", ".join(c if c in have else "NULL" for c in JOURNAL_EXTRA)
    q = f"SELECT id, valve, time, event, from_state, to_state, cause, by, {extra} FROM journal"
    cond: list[str] = []
    args: list[object] = []
    if valve is not None:
        cond.append("valve = ?")
        args.append(valve)
    if since is not None:
        cond.append("time >= ?")
        args.append(float(since))
    if cond:
        q += " WHERE " + " AND ".join(cond)
    q += " ORDER BY time, id"
    return [JournalEntry(*r) for r in con.execute(q, args)]


#: The journal's event for the late diagnosis of the window that raised the alarm.
DIAGNOSED = "diagnosed"


def last_raise(con: sqlite3.Connection, valve: str) -> dict[str, object] | None:
    """What the journal says of the valve's last raise (by a window): its time and
    cause, and its diagnosis (``diagnosis``, ``ranked``, ``condition``, ``action``,
    ``onset``) as given on the raise or by a later ``diagnosed`` row; None if none."""
    have = _journal_columns(con)
    extra = ", ".join(c if c in have else "NULL" for c in JOURNAL_EXTRA)
    row = con.execute(
        f"SELECT id, time, cause, {extra} FROM journal WHERE valve = ? AND event = 'window' "
        "AND to_state = 'unacknowledged' AND from_state != to_state "
        "ORDER BY time DESC, id DESC LIMIT 1",
        (valve,),
    ).fetchone()
    if row is None:
        return None
    later = con.execute(
        f"SELECT id, time, cause, {extra} FROM journal WHERE valve = ? AND event = ? "
        "AND id > ? ORDER BY id DESC LIMIT 1",
        (valve, DIAGNOSED, row[0]),
    ).fetchone()
    d = dict(zip(JOURNAL_EXTRA, (later or row)[3:], strict=True))
    d["raised"], d["detail"] = row[1], row[2]
    return d


def late_diagnoses(con: sqlite3.Connection, valve: str | None) -> list[tuple[object, ...]]:
    """Windows diagnosed after they were stored: (valve, window_seq, fault, diagnosis,
    ranked), oldest first (none in an older store)."""
    if "window_seq" not in _journal_columns(con):
        return []
    q = (
        "SELECT valve, window_seq, fault, diagnosis, ranked FROM journal WHERE "
        "window_seq IS NOT NULL AND event IN (?, ?)"
    )
    args: list[object] = [DIAGNOSED, "window_diagnosed"]
    if valve is not None:
        q += " AND valve = ?"
        args.append(valve)
    return list(con.execute(q + " ORDER BY id", args))


def last_change(con: sqlite3.Connection, valve: str) -> tuple[float, str] | None:
    """Time and cause of the valve's last alarm state change, or None."""
    row = con.execute(
        "SELECT time, cause FROM journal WHERE valve = ? AND from_state != to_state "
        "ORDER BY time DESC, id DESC LIMIT 1",
        (valve,),
    ).fetchone()
    return None if row is None else (row[0], row[1])
