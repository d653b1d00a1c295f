"""The monitor's store: an alarm journal and resumable state in SQLite, window verdicts in Parquet.

Layout of a store directory (schema version 1)::

    STORE/
      journal.sqlite            SQLite, WAL mode: tables meta, valve, journal
      windows/valve=V001/date=2026-12-15/part-000000000001-000000000040.parquet
      ...

``valve`` has one row per valve: the sequence number of its last committed window,
the time of its last sample, the streaming detector's resumable state (JSON), the
alarm's status and configuration (JSON), and the NE 107 status with the inputs it was
computed from. ``journal`` has one row per alarm state change (and per noted event such
as a gap in the samples): valve, time, event, from and to state, cause, by whom.

Each Parquet part holds consecutive windows of one valve and one UTC day, numbered by
the valve's window sequence (1, 2, ...), named after its first and last number.

Crash safety. Everything about one valve changes in one :meth:`Store.transaction`:
``BEGIN IMMEDIATE``; the caller adds windows, journal rows and the new state; at the
end the Parquet parts are written (to a temporary file, synced, renamed) and then the
valve row (with the new last window number) and the journal rows are committed
together. A kill at any point leaves either the old committed state or the new one:
a part renamed but not committed has numbers above the committed one, so readers
ignore it and :meth:`Store.recover` (run by the monitor when it starts) deletes it;
the monitor then produces those windows again under the same numbers. Readers also
drop repeated numbers, so no window is ever read twice, and every window whose
transaction committed (the only ones acknowledged as written) is read.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import logging
import math
import os
import re
import sqlite3
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .._errors import DataError, ParameterError
from ._alarms import AlarmConfig, AlarmEvent, AlarmStatus, Transition, initial_status, step
from ._status import NE107, TrainingEnvelope, WindowEvidence, device_status

__all__ = [
    "SCHEMA_VERSION",
    "WINDOW_COLUMNS",
    "JournalEntry",
    "Store",
    "StoreTransaction",
    "ValveState",
    "WindowRecord",
    "check_valve_name",
    "status_inputs_to_dict",
    "to_datetime",
]

logger = logging.getLogger(__name__)

SCHEMA_VERSION = 1
_DB = "journal.sqlite"
_WINDOWS = "windows"
_LOCK = ".monitor.lock"
_VALVE_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")
_PART_RE = re.compile(r"^part-(\d{12})-(\d{12})\.parquet$")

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
    by TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS journal_valve_time ON journal (valve, time);
"""

#: Columns of the window tables, in order (``valve`` comes from the partition path).
WINDOW_COLUMNS: tuple[str, ...] = (
    "seq",
    "start_time",
    "end_time",
    "energy_input",
    "energy_output",
    "energy_residual",
    "score",
    "threshold",
    "residual_rms_pct",
    "faulty",
    "status",
    "status_code",
)

_TS = pa.timestamp("us", tz="UTC")
_PA_SCHEMA = pa.schema(
    [
        ("seq", pa.int64()),
        ("start_time", _TS),
        ("end_time", _TS),
        ("energy_input", pa.float64()),
        ("energy_output", pa.float64()),
        ("energy_residual", pa.float64()),
        ("score", pa.float64()),
        ("threshold", pa.float64()),
        ("residual_rms_pct", pa.float64()),
        ("faulty", pa.bool_()),
        ("status", pa.string()),
        ("status_code", pa.int8()),
    ]
)


def check_valve_name(name: object) -> str:
    """Return ``name`` if it can name a valve (letters, digits, ``_ . -``; 1..64), else raise."""
    if not isinstance(name, str) or not _VALVE_RE.match(name):
        raise ParameterError(
            "A valve name must be 1..64 letters, digits, '_', '.' or '-' starting with a "
            f"letter or digit. Got {name!r} instead."
        )
    return name


def to_datetime(t: float | None) -> str | None:
    """Unix time in s as an ISO 8601 UTC text (``2026-12-15T10:00:00.000000+00:00``)."""
    if t is None:
        return None
    return _dt.datetime.fromtimestamp(t, tz=_dt.UTC).isoformat(timespec="microseconds")


@dataclass(frozen=True)
class WindowRecord:
    """One window verdict as stored.

    Attributes
    ----------
    seq : int
        The valve's window number, 1, 2, ... (consecutive over the valve's life).
    start_time, end_time : float
        Wall-clock time of the window's first sample and of the sample after its last
        (source time stamps), Unix s.
    energy_input, energy_output, energy_residual : float
        The window energies (sums of squares of the normalised signals).
    score, threshold : float
        The decision rule's score and threshold; faulty when score > threshold.
    residual_rms_pct : float
        Rms residual over the window, % of stroke.
    faulty : bool
        The verdict.
    status : NE107
        The valve's NE 107 status after this window.
    """

    seq: int
    start_time: float
    end_time: float
    energy_input: float
    energy_output: float
    energy_residual: float
    score: float
    threshold: float
    residual_rms_pct: float
    faulty: bool
    status: NE107


@dataclass(frozen=True)
class ValveState:
    """What the store keeps about one valve between runs.

    Attributes
    ----------
    valve : str
    window_seq : int
        Number of the last committed window (0: none yet).
    last_sample_time : float or None
        Source time of the last sample fed to the detector, Unix s.
    detector : dict or None
        :meth:`StreamingDetector.state` after that sample.
    alarm : AlarmStatus
    alarm_config : AlarmConfig
    status : NE107
    reasons : tuple of str
        Why the status is what it is.
    status_inputs : dict or None
        The inputs of :func:`device_status` other than the alarm (``envelope``,
        ``evidence``, ``signal_problem``), so that an operator action can update the
        status without the monitor.
    updated_at : float
        When this row was last written, Unix s.
    """

    valve: str
    window_seq: int = 0
    last_sample_time: float | None = None
    detector: dict[str, Any] | None = None
    alarm: AlarmStatus = field(default_factory=initial_status)
    alarm_config: AlarmConfig = field(default_factory=AlarmConfig)
    status: NE107 = NE107.CHECK_FUNCTION
    reasons: tuple[str, ...] = ("no window judged yet",)
    status_inputs: dict[str, Any] | None = None
    updated_at: float = 0.0


@dataclass(frozen=True)
class JournalEntry:
    """One row of the alarm journal."""

    id: int
    valve: str
    time: float
    event: str
    from_state: str
    to_state: str
    cause: str
    by: str

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["time"] = to_datetime(self.time)
        return d


def status_inputs_to_dict(
    envelope: TrainingEnvelope, evidence: WindowEvidence | None, signal_problem: str | None
) -> dict[str, Any]:
    """The JSON form of the status inputs kept in :attr:`ValveState.status_inputs`."""
    env = asdict(envelope)
    if math.isinf(env["max_stop_s"]):
        env["max_stop_s"] = None
    return {
        "envelope": env,
        "evidence": None if evidence is None else asdict(evidence),
        "signal_problem": signal_problem,
    }


def _status_from_inputs(st: ValveState, alarm: AlarmStatus) -> tuple[NE107, tuple[str, ...]]:
    si = st.status_inputs
    if si is None:
        env, ev, problem = TrainingEnvelope(), None, None
    else:
        e = dict(si["envelope"])
        if e.get("max_stop_s") is None:
            e["max_stop_s"] = math.inf
        env = TrainingEnvelope(**e)
        ev = None if si["evidence"] is None else WindowEvidence(**si["evidence"])
        problem = si["signal_problem"]
    r = device_status(
        alarm_state=alarm.state,
        alarm_active=alarm.active,
        evidence=ev,
        envelope=env,
        signal_problem=problem,
    )
    return r.status, r.reasons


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
        self._journal: list[tuple[float, str, str, str, str, str]] = []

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

    def add_transitions(self, transitions: Sequence[Transition]) -> None:
        """Journal alarm state changes."""
        for t in transitions:
            self._journal.append(
                (t.time, t.event, t.from_state.value, t.to_state.value, t.cause, t.by)
            )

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
        db = self.path / _DB
        if not db.is_file():
            if not create:
                what = "does not exist" if not self.path.exists() else "has no " + _DB
                raise DataError(f"{self.path} is not a valvewatch store ({what})")
            try:
                self.path.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise DataError(f"cannot create store {self.path}: {exc.strerror}") from None
        self._lock_fd: int | None = None
        try:
            self._con = sqlite3.connect(db, timeout=10.0, isolation_level=None)
            self._con.execute("PRAGMA journal_mode=WAL")
            self._con.execute("PRAGMA synchronous=FULL")
            if create:
                self._con.executescript(_SCHEMA)
                self._con.execute(
                    "INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                    (str(SCHEMA_VERSION),),
                )
            row = self._con.execute(
                "SELECT value FROM meta WHERE key = 'schema_version'"
            ).fetchone()
        except sqlite3.Error as exc:
            raise DataError(f"{self.path} is not a valvewatch store ({exc})") from None
        if row is None or row[0] != str(SCHEMA_VERSION):
            got = None if row is None else row[0]
            raise DataError(
                f"store {self.path} has schema version {got}; this valvewatch reads "
                f"version {SCHEMA_VERSION}"
            )
        if monitor:
            self._take_lock()
            self.recover()

    # --- life cycle ------------------------------------------------------------------

    def _take_lock(self) -> None:
        fd = os.open(self.path / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise DataError(f"store {self.path} is in use by another monitor") from None
        self._lock_fd = fd

    def close(self) -> None:
        """Close the database and release the monitor's lock."""
        self._con.close()
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def recover(self) -> list[Path]:
        """Delete window parts that were never committed (after a crash); return them.

        Only the monitor (the one window writer) may call this: a part being written
        by a running monitor would look uncommitted.
        """
        removed = []
        committed = {v: self._committed_seq(v) for v in self._valves_on_disk()}
        for valve, seq in committed.items():
            for part, first, _last in self._parts(valve):
                if first > seq:
                    part.unlink()
                    removed.append(part)
        root = self.path / _WINDOWS
        if root.is_dir():
            for tmp in root.rglob(".part-*"):
                tmp.unlink()
                removed.append(tmp)
        for p in removed:
            logger.warning("store %s: removed uncommitted %s", self.path, p.name)
        return removed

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
            if tx._windows:
                written = self._write_parts(valve, tx._windows)
            new = replace(tx.state, window_seq=tx.next_seq - 1)
            self._write_state(new)
            con.executemany(
                "INSERT INTO journal (valve, time, event, from_state, to_state, cause, by) "
                "VALUES (?, ?, ?, ?, ?, ?, ?)",
                [(valve, *row) for row in tx._journal],
            )
            con.execute("COMMIT")
        except BaseException:
            with contextlib.suppress(sqlite3.Error):
                con.execute("ROLLBACK")
            for p in written:
                p.unlink(missing_ok=True)
            raise

    def _write_parts(self, valve: str, records: list[WindowRecord]) -> list[Path]:
        by_day: dict[str, list[WindowRecord]] = {}
        for r in records:
            day = _dt.datetime.fromtimestamp(r.end_time, tz=_dt.UTC).date().isoformat()
            by_day.setdefault(day, []).append(r)
        out = []
        for day, recs in by_day.items():
            folder = self.path / _WINDOWS / f"valve={valve}" / f"date={day}"
            folder.mkdir(parents=True, exist_ok=True)
            name = f"part-{recs[0].seq:012d}-{recs[-1].seq:012d}.parquet"
            tmp = folder / f".{name}.tmp"
            _write_table(_records_table(recs), tmp)
            _publish_part(tmp, folder / name)
            out.append(folder / name)
        return out

    def _write_state(self, s: ValveState) -> None:
        self._con.execute(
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
            status, reasons = _status_from_inputs(st, alarm)
            tx.add_transitions(trans)
            tx.state = replace(
                st, alarm=alarm, status=status, reasons=reasons, updated_at=float(event.time)
            )
        return trans

    # --- reading ---------------------------------------------------------------------

    def valves(self) -> list[str]:
        """The valves the store knows, sorted."""
        return [r[0] for r in self._con.execute("SELECT valve FROM valve ORDER BY valve")]

    def state(self, valve: str) -> ValveState | None:
        """The committed state of one valve, or None if the store does not know it."""
        return self._read_state(check_valve_name(valve))

    def _read_state(self, valve: str) -> ValveState | None:
        row = self._con.execute(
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
            raise DataError(
                f"store {self.path}: valve {valve!r} has a malformed row: {exc}"
            ) from None

    def _committed_seq(self, valve: str) -> int:
        row = self._con.execute("SELECT window_seq FROM valve WHERE valve = ?", (valve,)).fetchone()
        return 0 if row is None else int(row[0])

    def _valves_on_disk(self) -> list[str]:
        root = self.path / _WINDOWS
        if not root.is_dir():
            return []
        return sorted(p.name[6:] for p in root.glob("valve=*") if p.is_dir())

    def _parts(self, valve: str) -> list[tuple[Path, int, int]]:
        out = []
        for p in (self.path / _WINDOWS / f"valve={valve}").glob("date=*/part-*.parquet"):
            m = _PART_RE.match(p.name)
            if m:
                out.append((p, int(m.group(1)), int(m.group(2))))
        return sorted(out, key=lambda x: x[1])

    def journal(self, valve: str | None = None, since: float | None = None) -> list[JournalEntry]:
        """Journal rows, oldest first, optionally of one valve and from a time (Unix s)."""
        q = "SELECT id, valve, time, event, from_state, to_state, cause, by FROM journal"
        cond: list[str] = []
        args: list[object] = []
        if valve is not None:
            cond.append("valve = ?")
            args.append(check_valve_name(valve))
        if since is not None:
            cond.append("time >= ?")
            args.append(float(since))
        if cond:
            q += " WHERE " + " AND ".join(cond)
        q += " ORDER BY time, id"
        return [JournalEntry(*r) for r in self._con.execute(q, args)]

    def alarms(self, *, include_normal: bool = False) -> list[dict[str, Any]]:
        """The valves' alarms (by default only those not in the normal state).

        Each is a dict: ``valve``, ``state``, ``raised_at`` (ISO 8601 or None),
        ``active``, ``acknowledged``, ``shelved_until``, ``chattering``,
        ``activations`` (within the chatter span), ``status`` (NE 107 key),
        ``status_code``, ``reasons``, ``last_change`` and ``cause`` (the last journal
        row).
        """
        out = []
        for valve in self.valves():
            st = self._read_state(valve)
            assert st is not None
            a = st.alarm
            if a.state.value == "normal" and not include_normal:
                continue
            last = self._con.execute(
                "SELECT time, cause FROM journal WHERE valve = ? AND from_state != to_state "
                "ORDER BY time DESC, id DESC LIMIT 1",
                (valve,),
            ).fetchone()
            out.append(
                {
                    "valve": valve,
                    "state": a.state.value,
                    "raised_at": to_datetime(a.raised_at),
                    "active": a.active,
                    "acknowledged": a.acknowledged,
                    "shelved_until": to_datetime(a.shelved_until),
                    "chattering": a.chattering(st.alarm_config),
                    "activations": len(a.activations),
                    "status": st.status.key,
                    "status_code": int(st.status),
                    "reasons": list(st.reasons),
                    "last_change": None if last is None else to_datetime(last[0]),
                    "cause": None if last is None else last[1],
                }
            )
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
            Columns ``valve`` then :data:`WINDOW_COLUMNS`; times are UTC date-times.
        """
        valves = [check_valve_name(valve)] if valve is not None else self.valves()
        since_day = (
            None
            if since is None
            else _dt.datetime.fromtimestamp(since, tz=_dt.UTC).date().isoformat()
        )
        frames = []
        for v in valves:
            committed = self._committed_seq(v)  # read before listing: a part renamed later is newer
            tables = []
            for p, first, _last in self._parts(v):
                if first > committed:
                    continue
                if since_day is not None and p.parent.name[5:] < since_day:
                    continue
                tables.append(pq.read_table(p, schema=_PA_SCHEMA))
            if not tables:
                continue
            df = pa.concat_tables(tables).to_pandas()
            df = df[df["seq"] <= committed].drop_duplicates("seq").sort_values("seq")
            df.insert(0, "valve", v)
            frames.append(df)
        if not frames:
            return _empty_history()
        out = pd.concat(frames, ignore_index=True)
        if since is not None:
            out = out[out["end_time"] >= pd.Timestamp(since, unit="s", tz="UTC")]
        if until is not None:
            out = out[out["end_time"] < pd.Timestamp(until, unit="s", tz="UTC")]
        return out.sort_values(["valve", "seq"]).reset_index(drop=True)


def _empty_history() -> pd.DataFrame:
    df = _PA_SCHEMA.empty_table().to_pandas()
    df.insert(0, "valve", pd.Series([], dtype=object))
    return df


def _times_us(t: Sequence[float]) -> pa.Array:
    return pa.array(np.round(np.asarray(t, dtype=np.float64) * 1e6).astype(np.int64), type=_TS)


def _records_table(recs: Sequence[WindowRecord]) -> pa.Table:
    return pa.table(
        {
            "seq": pa.array([r.seq for r in recs], pa.int64()),
            "start_time": _times_us([r.start_time for r in recs]),
            "end_time": _times_us([r.end_time for r in recs]),
            "energy_input": pa.array([r.energy_input for r in recs], pa.float64()),
            "energy_output": pa.array([r.energy_output for r in recs], pa.float64()),
            "energy_residual": pa.array([r.energy_residual for r in recs], pa.float64()),
            "score": pa.array([r.score for r in recs], pa.float64()),
            "threshold": pa.array([r.threshold for r in recs], pa.float64()),
            "residual_rms_pct": pa.array([r.residual_rms_pct for r in recs], pa.float64()),
            "faulty": pa.array([r.faulty for r in recs], pa.bool_()),
            "status": pa.array([NE107(r.status).key for r in recs], pa.string()),
            "status_code": pa.array([int(r.status) for r in recs], pa.int8()),
        },
        schema=_PA_SCHEMA,
    )


def _write_table(table: pa.Table, tmp: Path) -> None:
    """Write a Parquet file and sync it to disk."""
    pq.write_table(table, tmp)
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _publish_part(tmp: Path, final: Path) -> None:
    """Rename the synced temporary part into place and sync its folder."""
    os.replace(tmp, final)
    fd = os.open(final.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
