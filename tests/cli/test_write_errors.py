"""Every command that writes: a refused write is one line naming the file, exit 2, the old
file intact and no temporary left; SIGTERM cleans up like Ctrl-C; a device is never replaced."""

from __future__ import annotations

import errno
import os
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import valvewatch.cli._demo as cli_demo
from valvewatch import report
from valvewatch.cli import main
from valvewatch.evaluation import run_demo

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("inputs")
    data, model = d / "data.csv", d / "model.json"
    assert main(["-q", "simulate", "--out", str(data), "--samples", "1600", "--seed", "2"]) == 0
    argv = ["-q", "train", str(data), "--out", str(model), "--sigmoids", "0", "--starts", "1"]
    assert main(argv) == 0
    return {"data": data, "model": model}


@pytest.fixture(scope="module")
def demo_result():
    return run_demo(seed=0, trials=2)


def _commands(f: dict[str, Path], out: Path) -> dict[str, tuple[list[str], str]]:
    """Command line and output suffix of every command that writes."""
    d, m = str(f["data"]), str(f["model"])
    return {
        "simulate": (["simulate", "--samples", "300"], ".csv"),
        "train": (["train", d, "--sigmoids", "0", "--starts", "1"], ".json"),
        "predict": (["predict", m, d], ".parquet"),
        "detect": (["detect", m, d, "--rule", "threshold", "--threshold", "1", "--plot"], ".png"),
        "detect-csv": (
            ["detect", m, d, "--rule", "threshold", "--threshold", "1", "--csv"],
            ".parquet",
        ),
        "table1": (
            [
                "reproduce",
                "table1",
                "--model",
                m,
                "--trials",
                "2",
                "--train-trials",
                "2",
                "--calibration-windows",
                "100",
                "--false-alarm-rate",
                "0.05",
            ],
            ".json",
        ),
        "small-faults": (
            [
                "reproduce",
                "small-faults",
                "--model",
                m,
                "--trials",
                "2",
                "--healthy-windows",
                "10",
                "--calibration-windows",
                "100",
                "--false-alarm-rate",
                "0.05",
            ],
            ".json",
        ),
        "fig3": (["reproduce", "fig3", "--model", m, "--signals", "2"], ".png"),
        "fig5": (["reproduce", "fig5", "--model", m, "--samples", "100"], ".png"),
    }


def _argv(cmd: list[str], out: Path) -> list[str]:
    if cmd[0] == "detect":  # --plot or --csv takes the file
        return ["-q", *cmd, str(out), "--force"]
    return ["-q", *cmd, "--out", str(out), "--force"]


def _fail(monkeypatch, where: str, code: int) -> None:
    def boom(*args, **kwargs):
        raise OSError(code, os.strerror(code))

    if where == "create":  # e.g. a read-only file system: no file can be created
        monkeypatch.setattr(tempfile, "mkstemp", boom)
        monkeypatch.setattr(tempfile, "mkdtemp", boom)
    else:  # the data are written, publishing them fails
        monkeypatch.setattr(os, "replace", boom)
        monkeypatch.setattr(os, "rename", boom)


def _check_refused(capsys, rc: int, out: Path, old: bytes) -> str:
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert "Traceback" not in err
    line = err.splitlines()[-1]
    assert line.startswith("valvewatch ") and str(out) in line, line
    assert out.read_bytes() == old
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name], "temporary left"
    return line


COMMANDS = ("simulate", "train", "predict", "detect", "detect-csv", "table1", "small-faults",
            "fig3", "fig5")  # fmt: skip
FAILURES = (
    ("create", errno.EROFS, "read-only file system"),
    ("publish", errno.ENOSPC, "no space left"),
    ("create", errno.EACCES, "permission denied"),
    ("publish", errno.EPERM, "permission denied"),
)


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize(("where", "code", "reason"), FAILURES)
@pytest.mark.slow
def test_a_refused_write_is_one_line_and_keeps_the_old_file(
    files, tmp_path, monkeypatch, capsys, command, where, code, reason
):
    cmd, suffix = _commands(files, tmp_path)[command]
    out = tmp_path / f"out{suffix}"
    out.write_bytes(b"old contents\n")
    _fail(monkeypatch, where, code)
    line = _check_refused(capsys, main(_argv(cmd, out)), out, b"old contents\n")
    assert reason in line


def test_a_disk_that_fills_during_the_write_keeps_the_old_file(
    files, tmp_path, monkeypatch, capsys
):
    import pandas as pd

    real = pd.DataFrame.to_csv

    def half_then_full(self, path, *args, **kwargs):
        real(self.iloc[:10], path, *args, **kwargs)
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(pd.DataFrame, "to_csv", half_then_full)
    out = tmp_path / "pred.csv"
    out.write_text("old\n")
    rc = main(["-q", "predict", str(files["model"]), str(files["data"]), "--out", str(out),
               "--force"])  # fmt: skip
    _check_refused(capsys, rc, out, b"old\n")


def test_a_folder_that_cannot_be_written_is_one_line(files, capsys):
    # /sys refuses new files even to root
    out = Path("/sys/valvewatch-test-out.csv")
    rc = main(["-q", "simulate", "--samples", "100", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "Traceback" not in err and len(err.splitlines()) == 1
    assert str(out) in err and "cannot be written" in err
    assert not out.exists()


def test_a_file_name_too_long_is_one_line(tmp_path, capsys):
    out = tmp_path / ("x" * 300 + ".csv")
    rc = main(["-q", "simulate", "--samples", "100", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "file name too long" in err, err
    assert list(tmp_path.iterdir()) == []


def test_a_long_name_that_fits_is_written(tmp_path, capsys):
    # the name fits in 255 bytes, its temporary's prefix must not push it over
    out = tmp_path / ("x" * 246 + ".csv")
    assert main(["-q", "simulate", "--samples", "100", "--out", str(out)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_a_missing_folder_is_one_line(tmp_path, capsys):
    out = tmp_path / "no" / "such" / "sim.csv"
    assert main(["-q", "simulate", "--samples", "100", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "does not exist" in err and str(out) in err


def _special_files(tmp_path: Path) -> list[Path]:
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    out = [fifo]
    dev = tmp_path / "null.csv"
    try:  # a character device (as /dev/null) that is safe to lose if the test fails
        os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        out.append(dev)
    except (OSError, AttributeError):
        pass
    return out


def test_force_never_replaces_a_device_or_fifo(files, tmp_path, capsys):
    for node in _special_files(tmp_path):
        mode = node.stat().st_mode
        for argv in (
            ["simulate", "--samples", "100", "--out", str(node), "--force"],
            ["predict", str(files["model"]), str(files["data"]), "--out", str(node), "--force"],
        ):
            assert main(["-q", *argv]) == 2
            err = capsys.readouterr().err.strip()
            assert "not a regular file" in err and str(node) in err, err
            assert node.stat().st_mode == mode
    assert all(not p.name.startswith(".") for p in tmp_path.iterdir())


def test_the_library_writers_refuse_a_device_too(tmp_path):
    import pandas as pd

    from valvewatch._errors import OutputError
    from valvewatch.data import write_table

    for node in _special_files(tmp_path):
        with pytest.raises(OutputError, match="not a regular file"):
            write_table(pd.DataFrame({"a": [1.0]}), node)
        assert not stat.S_ISREG(node.stat().st_mode)


def test_reproduce_refuses_to_overwrite_its_own_model(files, tmp_path, capsys):
    model = tmp_path / "m.json"
    model.write_bytes(files["model"].read_bytes())
    before = model.read_bytes()
    for exp in ("table1", "small-faults"):
        argv = ["-q", "reproduce", exp, "--model", str(model), "--out", str(model), "--force"]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "is also an input file" in err and str(model) in err
        assert model.read_bytes() == before
    png = tmp_path / "m.png"
    png.write_bytes(b"model?")
    assert main(["-q", "reproduce", "fig5", "--model", str(png), "--out", str(png),
                 "--force"]) == 2  # fmt: skip
    assert "is also an input file" in capsys.readouterr().err


_SLOW_WRITER = """
import sys, time
import pandas as pd
real = pd.DataFrame.to_csv
def slow(self, path, *a, **k):
    real(self.iloc[:5], path, *a, **k)
    print("writing", flush=True)
    time.sleep(30)
pd.DataFrame.to_csv = slow
from valvewatch.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_sigterm_during_a_write_leaves_the_old_file_and_no_temporary(tmp_path):
    out = tmp_path / "sim.csv"
    out.write_text("old\n")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    argv = ["-q", "simulate", "--samples", "200", "--out", str(out), "--force"]
    proc = subprocess.Popen(
        [sys.executable, "-c", _SLOW_WRITER, *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "writing"  # inside the write, temporary exists
        assert any(p.name.startswith(".sim.csv.") for p in tmp_path.iterdir())
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert time.monotonic() - t0 < 20
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "terminated" in err and "Traceback" not in err
    assert out.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["sim.csv"]


@pytest.mark.slow
def test_an_interrupted_demo_leaves_no_folder_and_a_rerun_completes(
    demo_result, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(cli_demo, "run_demo", lambda **kw: demo_result)
    out = tmp_path / "demo"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "plot_fig5", interrupted)
    assert main(["-q", "demo", "--out", str(out), "--trials", "2"]) == 130
    assert list(tmp_path.iterdir()) == []  # neither the folder nor its temporary
    monkeypatch.undo()
    monkeypatch.setattr(cli_demo, "run_demo", lambda **kw: demo_result)
    capsys.readouterr()
    assert main(["-q", "demo", "--out", str(out), "--trials", "2"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"model.json", "summary.json", "fig5.png", "record-friction.csv"} <= names
    assert [p.name for p in tmp_path.iterdir()] == ["demo"]


@pytest.mark.parametrize(("where", "code", "reason"), FAILURES)
@pytest.mark.slow
def test_a_demo_that_cannot_write_keeps_the_old_folder(
    demo_result, tmp_path, monkeypatch, capsys, where, code, reason
):
    monkeypatch.setattr(cli_demo, "run_demo", lambda **kw: demo_result)
    out = tmp_path / "demo"
    out.mkdir()
    (out / "summary.json").write_text("old\n")
    _fail(monkeypatch, where, code)
    rc = main(["-q", "demo", "--out", str(out), "--trials", "2", "--force"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "Traceback" not in err and len(err.splitlines()) == 1, err
    assert str(out) in err and reason in err and ".tmp" not in err
    assert [p.name for p in out.iterdir()] == ["summary.json"]
    assert (out / "summary.json").read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["demo"]


@pytest.mark.slow
def test_demo_with_force_replaces_the_files_of_a_full_folder(
    demo_result, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(cli_demo, "run_demo", lambda **kw: demo_result)
    out = tmp_path / "demo"
    out.mkdir()
    (out / "summary.json").write_text("old\n")
    (out / "notes.txt").write_text("mine\n")
    assert main(["-q", "demo", "--out", str(out), "--trials", "2", "--force"]) == 0
    assert (out / "notes.txt").read_text() == "mine\n"
    s = (out / "summary.json").read_text()
    assert '"seed": 0' in s
    assert np.isfinite(np.loadtxt(out / "record-offset.csv", delimiter=",", skiprows=1)).all()
    assert [p.name for p in tmp_path.iterdir()] == ["demo"]


def test_main_restores_the_sigterm_handler(tmp_path):
    before = signal.getsignal(signal.SIGTERM)
    assert main(["-q", "simulate", "--samples", "50", "--out", str(tmp_path / "s.csv")]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


def test_demo_refuses_a_folder_name_too_long_or_a_fifo_before_any_work(tmp_path, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for out in (tmp_path / ("d" * 300), fifo):
        assert main(["-q", "demo", "--out", str(out), "--trials", "2", "--force"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(out) in err, err
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]
