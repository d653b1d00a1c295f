"""The store trusts and deletes only what it wrote; it fails in one line, never silently.

Each case of the issue: a stray file named like a part (it used to make the monitor's
start delete every real part of the valve), a foreign Parquet file, a truncated SQLite
file, a full disk and a read-only store (real ones, on a small tmpfs when the tests run
as root, skipped otherwise), and two monitors on one store.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from valvewatch._errors import DataError, ValvewatchError
from valvewatch.live import NE107, Store, TraceRecord, WindowRecord

T0 = 1_797_292_800.0  # 2026-12-15T00:00:00Z


def _rec(seq):
    end = T0 + 16.0 * seq
    return WindowRecord(seq, end - 16.0, end, 1.0, 2.0, 0.5, 0.1 * seq, 0.3, 0.2, False,
                        NE107.NORMAL)  # fmt: skip


def _trace(seq):
    import numpy as np

    end = T0 + 16.0 * seq
    z = np.full(160, 0.5, dtype=np.float32)
    return TraceRecord(seq, end - 16.0, end, 0.1, z, z, z)


def _commit(store, valve, first, n):
    with store.transaction(valve) as tx:
        recs = [_rec(k) for k in range(first, first + n)]
        tx.add_windows(recs)
        tx.add_traces([_trace(k) for k in range(first, first + n)])


def _build(path, n_commits=5, per=4):
    with Store(path, create=True, monitor=True) as s:
        for i in range(n_commits):
            _commit(s, "V001", 1 + i * per, per)
    return n_commits * per


def _files(path):
    return sorted(p.relative_to(path).as_posix() for p in Path(path).rglob("*") if p.is_file())


def test_a_stray_file_named_like_a_part_is_neither_read_nor_deletes_anything(tmp_path):
    path = tmp_path / "s"
    n = _build(path)
    before = _files(path)
    folder = path / "windows" / "valve=V001" / "date=2026-12-15"
    real = sorted(folder.glob("part-*.parquet"))
    # a copy of a real part under a name that claims windows 1..999, and one that claims
    # windows after the committed ones (as an uncommitted part of the monitor's would)
    stray = folder / "part-000000000001-000000000999.parquet"
    shutil.copy(real[1], stray)
    late = folder / f"part-{n + 1:012d}-{n + 5:012d}.parquet"
    shutil.copy(real[2], late)
    for _ in range(2):  # two monitor starts
        with Store(path, monitor=True) as s:
            assert s.recover() == []
            h = s.history("V001")
            assert h["seq"].tolist() == list(range(1, n + 1))  # each once, from real parts
            assert s.trace("V001").size == n * 160
    assert _files(path) == sorted([*before, stray.relative_to(path).as_posix(),
                                   late.relative_to(path).as_posix()])  # fmt: skip
    with Store(path) as s:  # and a compaction leaves them too
        s.compact()
        assert s.history("V001")["seq"].tolist() == list(range(1, n + 1))
    assert stray.exists() and late.exists()


def test_a_foreign_parquet_file_is_not_read(tmp_path, caplog):
    path = tmp_path / "s"
    n = _build(path)
    for sub in ("windows", "traces"):
        folder = path / sub / "valve=V001" / "date=2026-12-15"
        pq.write_table(
            pa.table({"x": [1, 2, 3]}), folder / "part-000000000002-000000000002.parquet.bak"
        )
        pq.write_table(pa.table({"seq": [7], "score": ["high"]}),
                       folder / "part-000000000100-000000000100.parquet")  # fmt: skip
    with Store(path, monitor=True) as s:
        assert s.recover() == []
        assert s.history()["seq"].tolist() == list(range(1, n + 1))
        assert s.trace("V001").size == n * 160
    named = [
        r.getMessage() for r in caplog.records if "not written by this store" in r.getMessage()
    ]
    assert len(set(named)) == 4  # each named (at each recovery), none deleted


def test_a_part_changed_after_it_was_written_is_not_trusted(tmp_path, caplog):
    path = tmp_path / "s"
    n = _build(path)
    folder = path / "windows" / "valve=V001" / "date=2026-12-15"
    victim = sorted(folder.glob("part-*.parquet"))[0]  # windows 1..4
    pq.write_table(pd.DataFrame({"seq": [1], "score": [99.0]}).pipe(pa.Table.from_pandas), victim)
    with Store(path) as s:
        h = s.history("V001")
    assert h["seq"].tolist() == list(range(5, n + 1))
    assert any("not the" in r.getMessage() and victim.name in r.getMessage()
               for r in caplog.records)  # fmt: skip


def test_a_store_written_before_the_catalogue_is_adopted(tmp_path):
    """An older store: its parts are catalogued by the old rules at the first writer's
    open; a stray part claiming more windows than were committed is not adopted."""
    import sqlite3

    path = tmp_path / "s"
    n = _build(path)
    folder = path / "windows" / "valve=V001" / "date=2026-12-15"
    shutil.copy(sorted(folder.glob("part-*.parquet"))[0],
                folder / "part-000000000001-000000000999.parquet")  # fmt: skip
    con = sqlite3.connect(path / "journal.sqlite")
    con.execute("DROP TABLE part")
    con.execute("DELETE FROM meta WHERE key = 'store_id'")
    con.commit()
    con.close()
    with Store(path) as s:  # a reader of the old store reads the files by the old rules
        assert s.history()["seq"].tolist() == list(range(1, n + 1))
    with Store(path, monitor=True) as s:
        assert s.recover() == []
        assert s.history()["seq"].tolist() == list(range(1, n + 1))
        assert s.trace("V001").size == n * 160
    assert (folder / "part-000000000001-000000000999.parquet").exists()


def test_a_truncated_database_is_one_line(tmp_path, capsys):
    from valvewatch.cli import main

    path = tmp_path / "s"
    _build(path, n_commits=40)
    db = path / "journal.sqlite"
    with contextlib.suppress(FileNotFoundError):
        (path / "journal.sqlite-wal").unlink()
        (path / "journal.sqlite-shm").unlink()
    size = db.stat().st_size
    with open(db, "r+b") as fh:
        fh.truncate(size // 2)
    with pytest.raises(DataError) as e:
        Store(path, monitor=True)
    assert "damaged" in str(e.value) or "not a valvewatch store" in str(e.value)
    for argv in (
        ["history", str(path)],
        ["alarms", str(path)],
        ["alarms", "ack", str(path), "V001"],
    ):
        rc = main(argv)
        err = capsys.readouterr().err.strip()
        assert rc == 2 and "\n" not in err and str(path) in err and "Traceback" not in err, err


@pytest.mark.parametrize("damage", ["empty", "missing"])
def test_parts_without_their_database_are_not_a_new_store(tmp_path, damage):
    path = tmp_path / "s"
    _build(path, n_commits=3)
    parts = {p: p.read_bytes() for p in path.rglob("*.parquet")}
    assert parts
    for name in ("journal.sqlite-wal", "journal.sqlite-shm"):
        with contextlib.suppress(FileNotFoundError):
            (path / name).unlink()
    db = path / "journal.sqlite"
    if damage == "empty":
        db.write_bytes(b"")
    else:
        db.unlink()
    with pytest.raises(DataError, match=f"holds window or trace parts but .* is {damage}"):
        Store(path, create=True, monitor=True)
    assert {p: p.read_bytes() for p in path.rglob("*.parquet")} == parts
    assert not db.exists() or db.stat().st_size == 0


def test_a_file_that_is_not_a_database(tmp_path, capsys):
    path = tmp_path / "s"
    path.mkdir()
    (path / "journal.sqlite").write_bytes(b"hello, this is not SQLite" * 100)
    with pytest.raises(DataError, match="not a valvewatch store"):
        Store(path, monitor=True)


# --- real full and read-only file systems (root only: a small tmpfs) -------------------


@pytest.fixture
def small_fs(tmp_path):
    """A 3 MiB tmpfs at ``tmp_path/fs``, unmounted at the end (skipped unless root)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("needs root to mount a small tmpfs")
    mnt = tmp_path / "fs"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mnt)],
                       capture_output=True, timeout=30)  # fmt: skip
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {r.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=30)


def test_a_full_disk_fails_in_one_line_and_the_store_stays_whole(small_fs):
    path = small_fs / "s"
    committed = 0
    error = None
    with Store(path, create=True, monitor=True) as s:
        for _ in range(10_000):
            try:
                _commit(s, "V001", committed + 1, 8)
            except ValvewatchError as exc:
                error = exc
                break
            committed += 8
        assert error is not None and committed > 0
        assert "\n" not in str(error) and str(path) in str(error)
        assert "no space left" in str(error).lower() or "full" in str(error).lower()
    # room again (a file removed by the operator): the store resumes where it was
    for p in small_fs.glob("filler*"):
        p.unlink()
    with Store(path, monitor=True) as s:
        s.recover()
        assert s.state("V001").window_seq == committed
        assert s.history("V001")["seq"].tolist() == list(range(1, committed + 1))
    assert not [p for p in path.rglob(".part-*")]


def test_a_read_only_store_is_read_and_refused_for_writing_in_one_line(small_fs, capsys):
    from valvewatch.cli import main

    path = small_fs / "s"
    n = _build(path)
    r = subprocess.run(
        ["mount", "-o", "remount,ro", str(small_fs)], capture_output=True, timeout=30
    )
    assert r.returncode == 0, r.stderr
    try:
        with pytest.raises(DataError) as e:
            Store(path, monitor=True)
        assert "\n" not in str(e.value) and str(path) in str(e.value)
        assert "cannot be written" in str(e.value)  # the store is whole, only read-only
        assert main(["history", str(path), "--json"]) == 0  # reading still works
        assert f'"seq": {n}' in capsys.readouterr().out
        assert main(["alarms", "ack", str(path), "V001"]) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and "Traceback" not in err and str(path) in err, err
    finally:
        subprocess.run(["mount", "-o", "remount,rw", str(small_fs)], capture_output=True)


def test_a_second_monitor_on_a_store_is_refused_in_one_line(tmp_path, model_file, capsys):
    pytest.importorskip("asyncua")
    from valvewatch.cli import main

    from .helpers import free_port
    from .test_monitor_cli import CONFIG

    cfg = tmp_path / "m.toml"
    cfg.write_text(CONFIG.format(port=free_port()))
    first = Store(tmp_path / "store", create=True, monitor=True)  # a monitor running on it
    try:
        assert main(["-q", "monitor", str(cfg), "--duration", "1"]) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and "in use by another monitor (process " in err, err
    finally:
        first.close()
