"""Compaction of the window parts: one file per finished valve-day, readers unchanged."""

from __future__ import annotations

import datetime as dt
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pandas as pd
import pytest

from valvewatch.live import NE107, Store, WindowRecord
from valvewatch.live.store._windows import WINDOWS, raw_parts

SRC = Path(__file__).resolve().parents[2] / "src"
DAY0 = dt.datetime(2026, 12, 14, 22, 0, tzinfo=dt.UTC).timestamp()  # 2 h before midnight
WINDOW_S = 600.0
TODAY = "2026-12-16"  # the store's last day (the monitor still writes to it)


def _build(path, valves=("V001", "V002"), n=400, per_commit=(3, 8)):
    """``n`` windows of 10 min per valve, from 2026-12-14 22:00 (3 days), committed in runs."""
    with Store(path, create=True) as s:
        for vi, v in enumerate(valves):
            seq, k = 0, 0
            while seq < n:
                m = min(per_commit[k % len(per_commit)], n - seq)
                k += 1
                with s.transaction(v) as tx:
                    recs = []
                    for j in range(m):
                        i = seq + j
                        end = DAY0 + (i + 1) * WINDOW_S
                        recs.append(
                            WindowRecord(
                                tx.next_seq + j, end - WINDOW_S, end, 1.0, 2.0, 0.1 * i,
                                0.01 * (i % 7) + vi, 0.05, 0.3, i % 7 == 6, NE107.NORMAL,
                            )
                        )  # fmt: skip
                    tx.add_windows(recs)
                seq += m


def _files(path, valve):
    out = {}
    for folder in sorted((Path(path) / WINDOWS / f"valve={valve}").glob("date=*")):
        out[folder.name[5:]] = len(raw_parts(folder))
    return out


def _reads(path):
    from valvewatch.web._data import StoreReader

    with Store(path) as s:
        h = s.history()
        h1 = s.history("V002", since=DAY0 + 30 * 3600)
    r = StoreReader(path)
    fleet = r.fleet(DAY0 + 4 * 86400)
    win = r.windows("V001", None, None, 2000)
    return h, h1, fleet, win


def _same(a, b):
    pd.testing.assert_frame_equal(a[0], b[0])
    pd.testing.assert_frame_equal(a[1], b[1])
    assert a[2] == b[2] and a[3] == b[3]


def test_compaction_leaves_one_file_per_finished_day_and_the_readers_unchanged(tmp_path):
    path = tmp_path / "s"
    _build(path)
    before = _reads(path)
    files = _files(path, "V001")
    assert list(files) == ["2026-12-14", "2026-12-15", "2026-12-16", "2026-12-17"]
    assert files["2026-12-15"] > 20  # many small files: what compaction is for
    with Store(path) as s:
        done = s.compact(before=TODAY)
    assert done is not None and {(c.valve, c.day) for c in done} == {
        (v, d) for v in ("V001", "V002") for d in ("2026-12-14", "2026-12-15")
    }
    assert sum(c.windows for c in done if c.valve == "V001") == 11 + 144
    after = _files(path, "V001")
    assert after["2026-12-14"] == after["2026-12-15"] == 1
    assert after["2026-12-16"] == files["2026-12-16"]  # not finished: left alone
    _same(before, _reads(path))
    with Store(path) as s:  # again: nothing left to do
        assert s.compact(before=TODAY) == []
        assert len(s.compact()) == 4  # today is the real one: every day of 2026 finished
    assert set(_files(path, "V001").values()) == {1}
    _same(before, _reads(path))


def test_only_recorded_parts_are_merged(tmp_path):
    path = tmp_path / "s"
    _build(path, valves=("V001",), n=30)
    root = path / WINDOWS
    with Store(path) as s:
        committed = s.state("V001").window_seq
        sid = s._sid
    # a part the store wrote but never committed (the monitor was killed before its
    # commit), and a stray file named like a part, beside the recorded ones
    from valvewatch.live.store._windows import write_parts

    extra = write_parts(root, "V001", [
        WindowRecord(committed + 1, DAY0 + 1, DAY0 + 2, 1, 1, 1, 9.0, 0.05, 1, True, NE107.NORMAL)
    ], sid)  # fmt: skip
    folder = root / "valve=V001" / "date=2026-12-14"
    stray = folder / "part-000000000001-000000000999.parquet"
    stray.write_bytes(b"not a part")
    with Store(path) as s:
        c = s.compact(before="2026-12-15")
    assert c is not None and [x.windows for x in c] == [11]
    assert extra[0].exists() and stray.exists()  # not the compaction's to touch
    with Store(path, monitor=True) as s:  # the monitor's start removes what it wrote only
        assert s.recover() == [] and not extra[0].exists()
        assert stray.read_bytes() == b"not a part"
        assert s.history()["seq"].tolist() == list(range(1, 31))


@pytest.mark.parametrize("step", ["written", "renamed", "recorded"])
@pytest.mark.slow
def test_a_kill_during_compaction_loses_and_doubles_nothing(tmp_path, step):
    path = tmp_path / "s"
    _build(path, valves=("V001",), n=200)
    before = _reads(path)
    code = f"""
import os, signal
from pathlib import Path
from valvewatch.live import Store
from valvewatch.live.store import _compact
real = _compact.compact_day
def kill(s):
    if s == {step!r}:
        os.kill(os.getpid(), signal.SIGKILL)
_compact.compact_day = lambda *a, **k: real(*a, _step=kill, **k)
import valvewatch.live.store._store as st
st.compact_day = _compact.compact_day
Store(Path({str(path)!r})).compact(before={TODAY!r})
"""
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stderr.decode()
    folder = path / WINDOWS / "valve=V001" / "date=2026-12-14"
    left = list(folder.iterdir())
    with Store(path) as s:
        recorded = [p for p in s._parts(path / WINDOWS, "V001") if p.path.parent == folder]
    if step == "written":  # the merged file not yet in place: a temporary file is left
        assert any(p.name.startswith(".part-") for p in left) and len(recorded) > 1
    elif step == "renamed":  # in place but not recorded: the old parts are read
        assert len(raw_parts(folder)) > len(recorded) > 1
    else:  # recorded, the old parts not yet deleted: they are no longer read
        assert len(raw_parts(folder)) > 1 and len(recorded) == 1
    _same(before, _reads(path))  # nothing lost or read twice meanwhile
    with Store(path) as s:
        s.compact(before=TODAY)
    with Store(path, monitor=True) as s:
        s.recover()
    assert not [p for p in folder.iterdir() if p.name.startswith(".part-")]
    assert _files(path, "V001")["2026-12-14"] == 1
    _same(before, _reads(path))


def test_readers_during_compaction_read_every_window_once(tmp_path):
    path = tmp_path / "s"
    _build(path, valves=("V001",), n=300, per_commit=(1, 2))
    from valvewatch.web._data import StoreReader

    want, _, fleet, _ = _reads(path)
    bad: list[object] = []
    stop = threading.Event()

    def read():
        with Store(path) as s:
            while not stop.is_set():
                try:
                    h = s.history()
                    if not h.equals(want):
                        bad.append(len(h))
                    if StoreReader(path).fleet(DAY0 + 4 * 86400) != fleet:
                        bad.append("fleet")
                except Exception as exc:  # any failure is the finding
                    bad.append(exc)

    t = threading.Thread(target=read)
    t.start()
    try:
        with Store(path) as s:
            s.compact(before=TODAY)
    finally:
        stop.set()
        t.join(60)
    assert not bad
    pd.testing.assert_frame_equal(want, _reads(path)[0])


@pytest.mark.slow
def test_the_monitor_compacts_finished_days_on_its_writer_thread(tmp_path):
    import time

    from valvewatch.live.store._writer import DayCompactor, StoreWriter

    path = tmp_path / "s"
    _build(path, n=300)
    before = _reads(path)
    w = StoreWriter(path).start()
    c = DayCompactor(w, ["V001", "V002"])
    now = dt.datetime(2026, 12, 16, 0, 0, 5, tzinfo=dt.UTC).timestamp()  # just after midnight
    for _ in range(500):
        c.step(now)
        if len(c.compacted) == 4:
            break
        time.sleep(0.01)
    w.close()
    assert {(x.valve, x.day) for x in c.compacted} == {
        (v, d) for v in ("V001", "V002") for d in ("2026-12-14", "2026-12-15")
    }
    assert _files(path, "V002")["2026-12-15"] == 1 and _files(path, "V002")["2026-12-16"] > 1
    _same(before, _reads(path))


def test_history_compact_on_the_command_line(tmp_path, capsys):
    from valvewatch.cli import main

    path = tmp_path / "s"
    _build(path, valves=("V001",), n=100, per_commit=(2,))
    assert _files(path, "V001")["2026-12-14"] == 6
    assert main(["history", str(path), "V001", "--compact", "--before", "2026-12-15"]) == 0
    out = capsys.readouterr().out
    assert out.strip() == "V001 2026-12-14: 6 files into one (11 windows)"
    assert main(["history", str(path), "--compact", "--before", "2026-12-15"]) == 0
    assert capsys.readouterr().out.strip() == "nothing to compact"
    assert main(["history", str(path), "--compact", "--before", "15.12.2026"]) == 2
    assert "--before must be a day as YYYY-MM-DD" in capsys.readouterr().err
    assert main(["history", str(path), "--before", "2026-12-15"]) == 2
    assert "--before goes with --compact" in capsys.readouterr().err
