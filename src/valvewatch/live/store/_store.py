"""The monitor's store: an alarm journal and resumable state in SQLite, window verdicts in Parquet.

Layout of a store directory (schema version 1)::

    STORE/
      journal.sqlite            SQLite, WAL mode: tables meta, valve, journal
      windows/valve=V001/date=2026-12-15/part-000000000001-000000000040.parquet
      traces/valve=V001/date=2026-12-15/part-000000000001-000000000040.parquet
      ...

``valve`` has one row per valve: the sequence number of its last committed window,
the time of its last sample, the streaming detector's resumable state (JSON), the
alarm's status and configuration (JSON), and the NE 107 status with the inputs it was
computed from. ``journal`` has one row per alarm state change (and per noted event such
as a gap in the samples): valve, time, event, from and to state, cause, by whom.

Each Parquet part holds consecutive windows of one valve and one UTC day, numbered by
the valve's window sequence (1, 2, ...), named after its first and last number. The
``traces`` parts hold the same windows' samples (measured input and position, predicted
position; :mod:`valvewatch.live.store._traces`), written in the same transaction by the same
rules; a store written before traces existed has none, and reads as having none.

Crash safety. Everything about one valve changes in one :meth:`Store.transaction`:
``BEGIN IMMEDIATE``; the caller adds windows, journal rows and the new state; at the
end the Parquet parts are written (to a temporary file, synced, renamed) and then the
valve row (with the new last window number), the parts' rows in the catalogue
(:mod:`._parts`) and the journal rows are committed together. A kill at any point
leaves either the old committed state or the new one: a part renamed but not committed
is not in the catalogue, so readers never read it, and :meth:`Store.recover` (run by
the monitor when it starts) deletes it, knowing it by the store's identity in its
metadata; the monitor then produces those windows again under the same numbers.
Readers also drop repeated numbers, so no window is ever read twice, and every window
whose transaction committed (the only ones acknowledged as written) is read.

Files the store did not write. Only catalogued parts are read, and only files that
carry the store's identity are ever deleted: a stray file named like a part, a foreign
Parquet file, any other file in the store's folders is left as it is and named once in
the log. A damaged database (a truncated file) is one :class:`DataError` line naming
the store; one monitor writes to a store at a time (a second is refused).
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import logging
import os
import sqlite3
import time
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..._errors import DataError, ParameterError
from ..alarms import AlarmEvent, Transition, step
from ._compact import Compaction, compact_day, compaction_lock, today_utc
from ._journal import (
    SCHEMA_VERSION,
    committed_seq,
    insert_journal,
    last_change,
    last_raise,
    late_diagnoses,
    open_database,
    read_state,
    select_journal,
    transition_row,
    write_state,
)
from ._parts import (
    Part,
    check_sizes,
    open_catalogue,
    record_parts,
    remove_leftovers,
    select_parts,
    unrecord_parts,
)
from ._records import (
    JournalEntry,
    ValveState,
    WindowRecord,
    alarm_dict,
    check_valve_name,
    status_from_inputs,
    status_inputs_to_dict,
    to_datetime,
)
from ._traces import TRACE_SCHEMA, TRACES, Trace, TraceRecord, read_trace, write_trace_parts
from ._windows import (
    WINDOW_COLUMNS,
    WINDOW_SCHEMA,
    WINDOWS,
    read_history,
    with_late_diagnoses,
    write_parts,
)

if TYPE_CHECKING:  # pandas only for reading the history: the monitor never loads it
    import pandas as pd

__all__ = [
    "SCHEMA_VERSION",
    "WINDOW_COLUMNS",
    "JournalEntry",
    "Store",
    "StoreTransaction",
    "Trace",
    "TraceRecord",
    "ValveState",
    "WindowRecord",
    "check_valve_name",
    "status_inputs_to_dict",
    "to_datetime",
]

logger = logging.getLogger(__name__)

_LOCK = ".monitor.lock"


class StoreTransaction:
    """The changes to one valve, committed together (see :meth:`Store.transaction`).

    Attributes
    ----------
    state : ValveState
        The valve's committed state when the transaction began; assign the new state
        to it (with :func:`dataclasses.replace`).
    """

    def __init__(self, store: Store, state: ValveState, is_new: bool) -> None:
        self._store = store
        self.state = state
        self.begin_state = state
        self.is_new = is_new
        self._windows: list[WindowRecord] = []
        self._traces: list[TraceRecord] = []
        self._journal: list[tuple[object, ...]] = []

    def add_windows(self, records: Sequence[WindowRecord]) -> None:
        """Add window verdicts; their numbers must continue the valve's sequence."""
        nxt = self.begin_state.window_seq + len(self._windows) + 1
        for r in records:
            if r.seq != nxt:
                raise ParameterError(
                    f"Window numbers of valve {self.state.valve!r} must be consecutive: "
                    f"expected {nxt}, got {r.seq}."
                )
            self._windows.append(r)
            nxt += 1

    def add_traces(self, traces: Sequence[TraceRecord]) -> None:
        """Add the samples of windows added in this transaction (by their numbers)."""
        self._traces.extend(traces)

    def add_transitions(self, transitions: Sequence[Transition]) -> None:
        """Journal alarm state changes (with their priority and any diagnosis)."""
        self._journal.extend(transition_row(t) for t in transitions)

    def note(self, time: float, event: str, cause: str, by: str = "") -> None:
        """Journal something that is not a state change (a gap, a restart)."""
        s = self.state.alarm.state.value
        self._journal.append((float(time), event, s, s, cause, by))

    @property
    def next_seq(self) -> int:
        """The number the next added window must have."""
        return self.begin_state.window_seq + len(self._windows) + 1


class Store:
    """A store directory (see the module's description).

    Parameters
    ----------
    path : str or path-like
        The store directory.
    create : bool
        Create it (and its tables) if it does not exist; otherwise a missing or
        foreign directory is a :class:`DataError`.
    monitor : bool
        Open as the one monitor that writes windows: takes a lock on the store
        (a second monitor is refused) and :meth:`recover` is run.
    """

    def __init__(
        self, path: str | os.PathLike[str], *, create: bool = False, monitor: bool = False
    ) -> None:
        self.path = Path(path)
        self._lock_fd: int | None = None
        self._con = open_database(self.path, create, check=monitor)
        try:
            if monitor:
                self._take_lock()
            self._sid = open_catalogue(self._con, self.path, writable=create or monitor)
            if monitor:
                self.recover()
        except BaseException:
            self.close()
            raise

    # --- life cycle ------------------------------------------------------------------

    def _take_lock(self) -> None:
        try:
            fd = os.open(self.path / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise DataError(
                f"store {self.path} cannot be written ({exc.strerror}); the monitor writes "
                "its store"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 32).decode("ascii", "replace").strip()
            os.close(fd)
            who = f" (process {holder})" if holder.isdigit() else ""
            raise DataError(
                f"store {self.path} is in use by another monitor{who}; one monitor writes a "
                "store: stop it, or give this one another [store] path"
            ) from None
        with contextlib.suppress(OSError):  # who holds it, for the next one's message
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._lock_fd = fd

    def close(self) -> None:
        """Close the database and release the monitor's lock."""
        with contextlib.suppress(sqlite3.Error):
            self._con.close()
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def recover(self) -> list[Path]:
        """Delete the files this store wrote and never recorded (a part whose transaction
        or compaction did not commit, a temporary file) and return them; name the others
        in the log (:func:`~._parts.remove_leftovers`). For the monitor only (a part a
        running monitor writes looks unrecorded); it waits for a running compaction."""
        if self._sid is None:
            return []
        with compaction_lock(self.path, wait=True):
            return remove_leftovers(self._con, self.path, (WINDOWS, TRACES), self._sid)

    def _parts(self, root: Path, valve: str) -> list[Part]:
        """The recorded parts of ``valve`` under ``root`` whose size is as written."""
        return check_sizes(select_parts(self._con, root, valve), self.path)

    def _lister(self, root: Path) -> Any:
        """``valve -> its readable parts`` for the readers (None: an old read-only store,
        whose parts on disk are read by the old rules)."""
        return None if self._sid is None else (lambda valve: self._parts(root, valve))

    def compact(
        self,
        valves: Sequence[str] | None = None,
        *,
        before: str | None = None,
        wait: bool = False,
        now: float | None = None,
    ) -> list[Compaction] | None:
        """Merge the window (and trace) parts of each finished valve-day into one file.

        Parameters
        ----------
        valves : sequence of str, optional
            The valves (default: every valve with windows).
        before : str, optional
            Compact the days before this UTC day, ``YYYY-MM-DD`` (default: today's,
            the day the monitor still writes to).
        wait : bool
            Wait for a compaction running on the store to end (default: return None).
        now : float, optional
            The time that decides today, Unix s (default: now).

        Returns
        -------
        list of Compaction, or None if another compaction holds the store.
        Safe while a monitor writes and readers read (see :mod:`._compact`).
        """
        day = before or today_utc(time.time() if now is None else now)
        names = None if valves is None else [check_valve_name(v) for v in valves]
        if self._sid is None:
            raise DataError(f"store {self.path} cannot be compacted: it cannot be written")
        with compaction_lock(self.path, wait=wait) as held:
            if not held:
                return None
            done = []
            for folder, schema in ((WINDOWS, WINDOW_SCHEMA), (TRACES, TRACE_SCHEMA)):
                root = self.path / folder
                for valve in names if names is not None else self.valves():
                    seq = committed_seq(self._con, valve)
                    by_day: dict[str, list[Part]] = {}
                    for part in self._parts(root, valve):
                        by_day.setdefault(part.day, []).append(part)
                    for d, parts in sorted(by_day.items()):
                        if d >= day or len(parts) <= 1:
                            continue
                        record = functools.partial(self._merged, root, valve)
                        c = compact_day(
                            root, valve, d, seq, parts, schema=schema, sid=self._sid, record=record
                        )
                        if c is not None:
                            done.append(c)
            return done

    def _merged(self, root: Path, valve: str, new: Path, old: list[Path]) -> None:
        """Record a compaction's merged part and forget the parts it holds, together."""
        self._con.execute("BEGIN IMMEDIATE")
        try:
            unrecord_parts(self._con, root, old)
            record_parts(self._con, root, valve, [new])
            self._con.execute("COMMIT")
        except BaseException:
            with contextlib.suppress(sqlite3.Error):
                self._con.execute("ROLLBACK")
            raise

    # --- writing ---------------------------------------------------------------------

    @contextlib.contextmanager
    def transaction(self, valve: str, *, must_exist: bool = False) -> Iterator[StoreTransaction]:
        """Change one valve atomically: windows, journal rows and state together.

        Parameters
        ----------
        valve : str
            The valve (created on commit if new, unless ``must_exist``).
        must_exist : bool
            Raise :class:`DataError` for a valve the store does not know.
        """
        check_valve_name(valve)
        con = self._con
        try:
            con.execute("BEGIN IMMEDIATE")
        except sqlite3.OperationalError as exc:
            raise DataError(f"store {self.path} cannot be written now: {exc}") from None
        written: list[Path] = []
        try:
            st = self._read_state(valve)
            if st is None and must_exist:
                known = ", ".join(self.valves()) or "none"
                raise DataError(f"store {self.path} has no valve {valve!r} (valves: {known})")
            tx = StoreTransaction(self, st or ValveState(valve), st is None)
            yield tx
            try:
                written = self._write_parts(valve, tx)
                new = replace(tx.state, window_seq=tx.next_seq - 1)
                self._write_state(new)
                if self._sid is not None:
                    for root in (self.path / WINDOWS, self.path / TRACES):
                        record_parts(con, root, valve, [p for p in written if root in p.parents])
                insert_journal(con, valve, tx._journal)
                con.execute("COMMIT")
            except (OSError, sqlite3.Error) as exc:  # a full disk, a read-only store, ...
                reason = (exc.strerror if isinstance(exc, OSError) else None) or str(exc)
                raise DataError(f"store {self.path} cannot be written: {reason}") from exc
        except BaseException:
            with contextlib.suppress(sqlite3.Error):
                con.execute("ROLLBACK")
            for p in written:
                p.unlink(missing_ok=True)
            raise

    def _write_parts(self, valve: str, tx: StoreTransaction) -> list[Path]:
        """Write a transaction's window verdicts and traces (the one writer of both)."""
        written: list[Path] = []
        try:
            if tx._windows:
                written += write_parts(self.path / WINDOWS, valve, tx._windows, self._sid)
            if tx._traces:
                written += write_trace_parts(self.path / TRACES, valve, tx._traces, self._sid)
        except BaseException:
            for p in written:
                p.unlink(missing_ok=True)
            raise
        return written

    def _write_state(self, s: ValveState) -> None:
        write_state(self._con, s)

    def operator_event(self, valve: str, event: AlarmEvent) -> tuple[Transition, ...]:
        """Apply an operator's action (acknowledge, shelve, ...) to a stored alarm.

        The alarm is stepped with the valve's stored configuration, the transitions are
        journaled and the NE 107 status is updated, in one transaction.

        Raises
        ------
        DataError
            If the store has no such valve.
        """
        with self.transaction(valve, must_exist=True) as tx:
            st = tx.state
            alarm, trans = step(st.alarm, event, st.alarm_config)
            status, reasons = status_from_inputs(st, alarm)
            tx.add_transitions(trans)
            tx.state = replace(
                st, alarm=alarm, status=status, reasons=reasons, updated_at=float(event.time)
            )
        return trans

    # --- reading ---------------------------------------------------------------------

    def data_version(self) -> int:
        """A number that changes when another connection commits to the store.

        SQLite's ``PRAGMA data_version`` of this connection: cheap enough to ask many
        times a second, so a reader that keeps one connection open knows whether
        anything (a window, an alarm action) was committed since it last looked. Its
        value means nothing across connections, and this connection's own commits do
        not change it.
        """
        return int(self._con.execute("PRAGMA data_version").fetchone()[0])

    def valves(self) -> list[str]:
        """The valves the store knows, sorted."""
        return [r[0] for r in self._con.execute("SELECT valve FROM valve ORDER BY valve")]

    def state(self, valve: str) -> ValveState | None:
        """The committed state of one valve, or None if the store does not know it."""
        return self._read_state(check_valve_name(valve))

    def _read_state(self, valve: str) -> ValveState | None:
        return read_state(self._con, valve, self.path)

    def journal(self, valve: str | None = None, since: float | None = None) -> list[JournalEntry]:
        """Journal rows, oldest first, optionally of one valve and from a time (Unix s)."""
        return select_journal(self._con, None if valve is None else check_valve_name(valve), since)

    def alarms(self, *, include_normal: bool = False) -> list[dict[str, Any]]:
        """The valves' alarms (by default only those not in the normal state).

        Each is a dict: ``valve``, ``state``, ``raised_at`` (ISO 8601 or None),
        ``active``, ``acknowledged``, ``shelved_until``, ``chattering``,
        ``activations`` (within the chatter span), ``status`` (NE 107 key),
        ``status_code``, ``reasons``, ``last_change`` and ``cause`` (the last journal
        row), ``priority`` (ISA-18.2: high, medium or low), and ``diagnosis`` (the
        diagnosis in words journaled when the alarm was last raised, or None) with
        ``ranked`` (its hypotheses: fault, score, probability, size, unit, interval).
        """
        out = []
        for valve in self.valves():
            st = self._read_state(valve)
            assert st is not None
            a = st.alarm
            if a.state.value == "normal" and not include_normal:
                continue
            last = last_change(self._con, valve)
            diag = last_raise(self._con, valve) if a.raised_at is not None else None
            out.append(alarm_dict(st, last, diag))
        return out

    def history(
        self,
        valve: str | None = None,
        since: float | None = None,
        until: float | None = None,
    ) -> pd.DataFrame:
        """Committed window verdicts, by valve and end time.

        Parameters
        ----------
        valve : str, optional
            One valve (default: all).
        since, until : float, optional
            Keep windows whose end time is in ``[since, until)``, Unix s.

        Returns
        -------
        pandas.DataFrame
            Columns ``valve`` then :data:`WINDOW_COLUMNS` (with late diagnoses); UTC times.
        """
        valves = [check_valve_name(valve)] if valve is not None else self.valves()
        root = self.path / WINDOWS
        h = read_history(root, valves, functools.partial(committed_seq, self._con), since, until,
                         self._lister(root))  # fmt: skip
        return with_late_diagnoses(h, late_diagnoses(self._con, valve and valves[0]))

    def late_diagnoses(self, valve: str) -> int:
        """How many of the valve's windows were diagnosed after they were stored."""
        return len(late_diagnoses(self._con, check_valve_name(valve)))

    def trace(self, valve: str, since: float | None = None, until: float | None = None) -> Trace:
        """The committed samples of one valve whose time is in ``[since, until)``, Unix s.

        Measured input and position and predicted position at the model's ``dt`` (see
        :mod:`valvewatch.live.store._traces`); none for a store written before traces existed.
        """
        v = check_valve_name(valve)
        root = self.path / TRACES
        return read_trace(root, v, committed_seq(self._con, v), since, until, self._lister(root))
