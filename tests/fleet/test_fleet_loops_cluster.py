"""``fleet loop-check`` beyond one machine's workers and under a signal: a Dask cluster of
worker processes on 127.0.0.1 gives the local table bit for bit, and SIGTERM in the middle
of a run ends it at once with one line, whole files and no temporary, after which a re-run
skips the loops already checked and gives the table of an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from valvewatch.data import LoopRecord
from valvewatch.fleet import fleet_loop_check, loops_path, read_loop_manifest
from valvewatch.loops import SimulatedCase, simulated_case

SRC = Path(__file__).resolve().parents[2] / "src"

CASES = {
    "FIC-ST": SimulatedCase("flow", "stiction", 4.0, 1.0, "choudhury", 21),
    "PIC-ST": SimulatedCase("pressure", "stiction", 6.0, 3.0, "he", 22),
    "FIC-OK": SimulatedCase("flow", "aggressive", 0.0, 0.0, "choudhury", 23),
    "TIC-OK": SimulatedCase("temperature", "outside", 0.0, 0.0, "choudhury", 24),
}


def _write(rec: LoopRecord, path: Path) -> None:
    frame = pd.DataFrame({"time_s": rec.time_s, "OP": rec.op, "PV": rec.pv, "SP": rec.sp})
    frame.to_csv(path, index=False)


def _plant(root: Path, copies: int = 1) -> Path:
    """The cases as CSV files (each ``copies`` times, as loops of their own) and their
    manifest."""
    (root / "data").mkdir(parents=True)
    rows = []
    for name, case in CASES.items():
        _write(simulated_case(case), root / "data" / f"{name}.csv")
        kind = case.loop_type
        rows += [f"{name}-{i:03d},data/{name}.csv,{kind}" for i in range(copies)]
    (root / "manifest.csv").write_text("loop,path,loop-type\n" + "\n".join(rows) + "\n")
    return root / "manifest.csv"


def _table(out: Path) -> pd.DataFrame:
    return pd.read_parquet(loops_path(out)).drop(columns=["seconds"], errors="ignore")


@pytest.mark.slow
def test_a_dask_cluster_of_worker_processes_gives_the_local_table(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    m = read_loop_manifest(_plant(tmp_path / "plant"))
    local = fleet_loop_check(m, tmp_path / "local", workers=1)
    assert [o.state for o in local.outcomes] == ["done"] * len(CASES)
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        protocol="tcp://",
        host="127.0.0.1",
        scheduler_port=0,
    ) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        run = fleet_loop_check(m, tmp_path / "dask", scheduler=addr)
    assert [o.state for o in run.outcomes] == ["done"] * len(CASES)
    pd.testing.assert_frame_equal(_table(tmp_path / "dask"), _table(tmp_path / "local"))
    assert (_table(tmp_path / "dask")["stiction"] == "stiction").sum() >= 1


@pytest.mark.slow
def test_sigterm_mid_run_leaves_whole_files_and_a_rerun_finishes(tmp_path: Path) -> None:
    manifest = _plant(tmp_path / "plant", copies=12)
    m = read_loop_manifest(manifest)
    out = tmp_path / "res"
    argv = ["fleet", "loop-check", str(manifest), "--out", str(out), "--workers", "2"]
    code = "import sys; from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "-q", *argv], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, env=env, start_new_session=True,
    )  # fmt: skip
    receipts = out / "receipts" / "loops"  # a receipt per loop checked (docs/loops.md)
    try:
        t_end = time.monotonic() + 180
        while not (receipts.is_dir() and len(list(receipts.glob("*.json"))) >= 3):
            assert proc.poll() is None and time.monotonic() < t_end, proc.stderr
            time.sleep(0.05)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert time.monotonic() - t0 < 30
    if proc.returncode == 0:  # the run ended before the signal reached it
        pytest.skip("every loop was checked before the signal arrived")
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.strip() == "valvewatch: terminated", err
    left = [p for p in out.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]
    assert left == []
    done_before = len(list(receipts.glob("*.json")))
    assert 3 <= done_before < len(m.loops)
    again = fleet_loop_check(m, out, workers=2)
    states = [o.state for o in again.outcomes]
    assert states.count("skipped") == done_before
    assert states.count("done") == len(m.loops) - done_before
    whole = fleet_loop_check(m, tmp_path / "whole", workers=2)
    assert all(o.state == "done" for o in whole.outcomes)
    pd.testing.assert_frame_equal(_table(out), _table(tmp_path / "whole"))
