"""The store: journal and state in SQLite, windows in Parquet, crash safety under SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from valvewatch import DataError, ParameterError
from valvewatch.live import NE107, AlarmState, Shelve, Window, step
from valvewatch.live._status import TrainingEnvelope, WindowEvidence
from valvewatch.live.store._store import Store, WindowRecord, status_inputs_to_dict

SRC = Path(__file__).resolve().parents[2] / "src"
T0 = 1_797_292_800.0  # 2026-12-15T00:00:00Z


def rec(seq, t0=T0, faulty=False, status=NE107.NORMAL):
    return WindowRecord(
        seq=seq,
        start_time=t0 + 16.0 * (seq - 1),
        end_time=t0 + 16.0 * seq,
        energy_input=1.0 * seq,
        energy_output=2.0 * seq,
        energy_residual=0.5 * seq,
        score=0.1 * seq,
        threshold=0.3,
        residual_rms_pct=0.25 * seq,
        faulty=faulty,
        status=status,
    )


def test_new_store_layout_and_wal(tmp_path):
    with Store(tmp_path / "s", create=True) as s:
        assert s.valves() == [] and s.alarms() == [] and s.history().empty
        assert list(s.history().columns)[:3] == ["valve", "seq", "start_time"]
    con = sqlite3.connect(tmp_path / "s" / "journal.sqlite")
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_missing_or_foreign_store(tmp_path):
    with pytest.raises(DataError, match=r"not a valvewatch store \(does not exist"):
        Store(tmp_path / "nope")
    (tmp_path / "d").mkdir()
    with pytest.raises(DataError, match=r"has no journal\.sqlite"):
        Store(tmp_path / "d")
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "journal.sqlite").write_text("not a database")
    with pytest.raises(DataError, match="not a valvewatch store"):
        Store(tmp_path / "e")


def test_windows_journal_and_state_round_trip(tmp_path):
    with Store(tmp_path / "s", create=True) as s:
        with s.transaction("V001") as tx:
            assert tx.is_new and tx.next_seq == 1
            a = tx.state.alarm
            trans = []
            for k in (1, 2):
                a, tr = step(a, Window(T0 + 16.0 * k, True))
                trans += tr
            tx.add_windows([rec(1, faulty=True), rec(2, faulty=True)])
            tx.add_transitions(trans)
            tx.state = replace(
                tx.state, alarm=a, detector={"n_seen": 320}, last_sample_time=T0 + 31.9
            )
            tx.note(T0 + 40.0, "gap", "no samples for 8 s")  # in the state just set
        with s.transaction("V001") as tx:
            assert tx.next_seq == 3
            tx.add_windows([rec(3)])
        with pytest.raises(ParameterError, match="expected 4, got 6"), s.transaction("V001") as tx:
            tx.add_windows([rec(6)])
        st = s.state("V001")
        assert st.window_seq == 3 and st.detector == {"n_seen": 320}
        assert st.last_sample_time == T0 + 31.9 and st.alarm.state is AlarmState.UNACKNOWLEDGED
        h = s.history("V001")
        assert h["seq"].tolist() == [1, 2, 3]
        assert h["end_time"].iloc[0] == pd.Timestamp("2026-12-15T00:00:16Z")
        assert h["score"].tolist() == pytest.approx([0.1, 0.2, 0.3])
        assert h["status"].tolist() == ["normal"] * 3 and h["faulty"].tolist() == [
            True,
            True,
            False,
        ]
        j = s.journal("V001")
        assert [(e.event, e.from_state, e.to_state) for e in j] == [
            ("window", "normal", "unacknowledged"),
            ("gap", "unacknowledged", "unacknowledged"),
        ]
        (al,) = s.alarms()
        assert al["valve"] == "V001" and al["state"] == "unacknowledged"
        assert al["raised_at"] == "2026-12-15T00:00:32.000000+00:00"
        assert al["cause"].startswith("2 of the last 2")
    parts = sorted((tmp_path / "s" / "windows" / "valve=V001" / "date=2026-12-15").iterdir())
    assert [p.name for p in parts] == [
        "part-000000000001-000000000002.parquet",
        "part-000000000003-000000000003.parquet",
    ]
    # the partitioned layout reads with plain pandas (hive partitions)
    df = pd.read_parquet(tmp_path / "s" / "windows")
    assert len(df) == 3 and set(df["valve"].astype(str)) == {"V001"}


def test_history_filters_by_time_and_day(tmp_path):
    with Store(tmp_path / "s", create=True) as s:
        with s.transaction("V001") as tx:  # spans midnight: two day partitions
            tx.add_windows([rec(k, t0=T0 - 48.0) for k in range(1, 7)])
        with s.transaction("V002") as tx:
            tx.add_windows([rec(1)])
        days = sorted(p.name for p in (tmp_path / "s/windows/valve=V001").iterdir())
        assert days == ["date=2026-12-14", "date=2026-12-15"]
        assert len(s.history()) == 7
        assert s.history("V001", since=T0)["seq"].tolist() == [3, 4, 5, 6]
        assert s.history("V001", since=T0, until=T0 + 32)["seq"].tolist() == [3, 4]
        assert s.history("V002")["valve"].tolist() == ["V002"]


def test_failed_transaction_leaves_nothing(tmp_path):
    with Store(tmp_path / "s", create=True) as s:
        with s.transaction("V001") as tx:
            tx.add_windows([rec(1)])
        with pytest.raises(RuntimeError), s.transaction("V001") as tx:
            tx.add_windows([rec(2)])
            tx.note(T0, "gap", "x")
            raise RuntimeError("boom")
        assert s.state("V001").window_seq == 1 and s.journal() == []
        assert s.history()["seq"].tolist() == [1]
        assert len(list((tmp_path / "s" / "windows").rglob("*.parquet"))) == 1


def test_operator_event_updates_alarm_and_status(tmp_path):
    env = TrainingEnvelope()
    with Store(tmp_path / "s", create=True) as s:
        with s.transaction("V001") as tx:
            a = tx.state.alarm
            for k in (1, 2):
                a, tr = step(a, Window(T0 + k, True))
                tx.add_transitions(tr)
            tx.state = replace(
                tx.state,
                alarm=a,
                status=NE107.MAINTENANCE_REQUIRED,
                status_inputs=status_inputs_to_dict(env, WindowEvidence(0.1, 0.9, 0, 0.0), None),
            )
        tr = s.operator_event("V001", Shelve(T0 + 10, 8 * 3600.0, by="op"))
        assert [t.to_state for t in tr] == [AlarmState.SHELVED]
        st = s.state("V001")
        assert st.status is NE107.CHECK_FUNCTION and st.reasons == ("alarm shelved",)
        assert s.journal()[-1].by == "op" and "8 h" in s.journal()[-1].cause
        with pytest.raises(DataError, match=r"no valve 'V009' \(valves: V001"):
            s.operator_event("V009", Shelve(T0, 1.0))


def test_second_monitor_is_refused(tmp_path):
    a = Store(tmp_path / "s", create=True, monitor=True)
    try:
        with pytest.raises(DataError, match="in use by another monitor"):
            Store(tmp_path / "s", monitor=True)
        Store(tmp_path / "s").close()  # readers are fine
    finally:
        a.close()
    Store(tmp_path / "s", monitor=True).close()


# --- crash safety: a real SIGKILL at each step of a commit -------------------------------

_WRITER = textwrap.dedent(
    """
    import os, signal, sys
    from dataclasses import replace
    sys.path.insert(0, {src!r})
    import valvewatch.live.store._store as S
    import valvewatch.live.store._windows as W
    from test_store_helpers import rec

    path, point = sys.argv[1], sys.argv[3]
    total, at, size = int(sys.argv[2]), int(sys.argv[4]), int(sys.argv[5])
    calls = {{"n": 0}}

    def die():
        os.kill(os.getpid(), signal.SIGKILL)

    def maybe(name, fn):
        def wrapped(*a, **k):
            out = fn(*a, **k)
            if point == name:
                calls["n"] += 1
                if calls["n"] == at:
                    die()
            return out
        return wrapped

    W._write_table = maybe("write", W._write_table)
    W._publish_part = maybe("publish", W._publish_part)
    S.Store._write_state = maybe("state", S.Store._write_state)
    store = S.Store(path, create=True, monitor=True)
    while True:
        st = store.state("V001")
        seq = 0 if st is None else st.window_seq
        if seq >= total:
            break
        last = min(seq + size, total)
        with store.transaction("V001") as tx:
            recs = [rec(k) for k in range(seq + 1, last + 1)]
            tx.add_windows(recs)
            tx.note(recs[-1].end_time, "batch", f"windows {{seq + 1}}..{{last}}")
            tx.state = replace(tx.state, detector={{"n": last}},
                               last_sample_time=recs[-1].end_time)
        if point == "after" and last == size * at:
            die()
        print("ack", last, flush=True)
    store.close()
    """
)


@pytest.fixture
def writer(tmp_path):
    helpers = tmp_path / "test_store_helpers.py"
    # windows 16 s apart starting 40 s before midnight: batches can span two days
    helpers.write_text(
        "from valvewatch.live.store._store import WindowRecord\n"
        "from valvewatch.live import NE107\n"
        f"T0 = {T0 - 40.0!r}\n"
        "def rec(seq):\n"
        "    return WindowRecord(seq, T0 + 16.0 * (seq - 1), T0 + 16.0 * seq, 1.0 * seq,\n"
        "        2.0 * seq, 0.5 * seq, 0.1 * seq, 0.3, 0.25 * seq, False, NE107.NORMAL)\n"
    )
    script = tmp_path / "writer.py"
    script.write_text(_WRITER.format(src=str(SRC)))

    def run(store, total, point="none", at=0, size=3):
        p = subprocess.run(
            [sys.executable, str(script), str(store), str(total), point, str(at), str(size)],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
            env={**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{tmp_path}"},
        )
        acked = [int(line.split()[1]) for line in p.stdout.splitlines() if line.startswith("ack")]
        sys.stderr.write(p.stderr)  # shown by pytest when the test fails
        return p.returncode, acked

    return run


@pytest.mark.parametrize(
    ("point", "at"),
    [("write", 2), ("write", 3), ("publish", 2), ("publish", 3), ("state", 2), ("after", 1)],
)
@pytest.mark.slow
def test_sigkill_at_any_step_loses_and_doubles_nothing(tmp_path, writer, point, at):
    store = tmp_path / "s"
    rc, acked = writer(store, 12, point, at)
    assert rc == -signal.SIGKILL
    last_ack = max(acked, default=0)
    # a reader before recovery sees exactly the committed windows
    with Store(store) as r:
        st = r.state("V001")
        committed = 0 if st is None else st.window_seq
        assert committed in (last_ack, last_ack + 3)
        assert r.history("V001")["seq"].tolist() == list(range(1, committed + 1))
        if st is not None:  # state and windows were committed together
            assert st.detector == {"n": committed}
            assert [e.cause for e in r.journal()][-1] == f"windows {committed - 2}..{committed}"
    # the monitor restarts, removes what was never committed, and carries on in batches
    # of another size (so a part left over from the crash is not simply overwritten)
    rc, acked = writer(store, 12, size=2)
    assert rc == 0 and acked[0] == committed + 2 and acked[-1] == 12
    with Store(store) as r:
        h = r.history("V001")
        assert h["seq"].tolist() == list(range(1, 13))
        assert h["score"].tolist() == pytest.approx([0.1 * k for k in range(1, 13)])
        spans = [e.cause.split()[1].split("..") for e in r.journal()]
        covered = [k for a, b in spans for k in range(int(a), int(b) + 1)]
        assert covered == list(range(1, 13))  # every window journaled once, in order
    files = [p.name for p in (store / "windows").rglob("*") if p.is_file()]
    assert not [f for f in files if f.startswith(".")]
    seqs = []
    for p in (store / "windows").rglob("part-*.parquet"):
        seqs += pd.read_parquet(p)["seq"].tolist()
    assert sorted(seqs) == list(range(1, 13))  # on disk too: nothing twice


def test_store_json_is_plain(tmp_path):
    with Store(tmp_path / "s", create=True) as s, s.transaction("V001") as tx:
        tx.state = replace(tx.state, detector={"u": [0.5, 0.25]})
    con = sqlite3.connect(tmp_path / "s" / "journal.sqlite")
    row = con.execute("SELECT detector_state, alarm_status FROM valve").fetchone()
    assert json.loads(row[0]) == {"u": [0.5, 0.25]}
    assert json.loads(row[1])["state"] == "normal"


def test_verdicts_are_stored_and_read_from_faulty_in_older_parts(tmp_path, monkeypatch):
    """The store keeps each window's verdict word; parts written before it had the
    column (here: written without it) read their verdicts from ``faulty``."""
    import pyarrow.parquet as pq

    from valvewatch.live.store import _windows
    from valvewatch.pipeline import STORE_COLUMNS, VERDICTS

    with Store(tmp_path / "s", create=True) as s:
        with s.transaction("V001") as tx:
            tx.add_windows([rec(1), replace(rec(2), verdict="signal problem")])
        new = _windows._records_table
        monkeypatch.setattr(_windows, "_records_table", lambda r: new(r).drop_columns("verdict"))
        with s.transaction("V001") as tx:
            tx.add_windows([rec(3, faulty=True), rec(4)])
        day = tmp_path / "s" / "windows" / "valve=V001" / "date=2026-12-15"
        assert "verdict" in pq.read_schema(day / "part-000000000001-000000000002.parquet").names
        old = day / "part-000000000003-000000000004.parquet"
        assert "verdict" not in pq.read_schema(old).names
        h = s.history("V001")
        assert list(h.columns) == ["valve", *STORE_COLUMNS]
        assert h["verdict"].tolist() == ["normal", "signal problem", "faulty", "normal"]
        assert set(h["verdict"]) <= set(VERDICTS)
