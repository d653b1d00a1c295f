"""Nothing a user has is overwritten by the fleet, and hostile input ends in one line.

``fleet report --out`` and ``fleet simulate`` refuse an existing file without
``--force``; ``fleet train`` never replaces a model file it did not write (it records
the SHA-256 of each it wrote); ``fleet detect --out`` may not be the models folder, and
a summary or window tables there that no fleet detect wrote are never replaced; a
NUL, an overlong line and a scheduler address no client can dial are one line on
stderr and exit 2, at once.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.fleet import fleet_train, read_manifest, simulate_fleet

SRC = Path(__file__).resolve().parents[2] / "src"

FAST = {"sigmoids": "2", "starts": "1", "na": "1", "nb": "1", "nk": "1", "n-du": "0",
        "average": "1", "references": "0"}  # fmt: skip


def _run(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, list[str], str]:
    capsys.readouterr()
    code = main(argv)
    out, err = capsys.readouterr()
    return code, err.strip().splitlines(), out


@pytest.fixture(scope="module")
def plant(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("safe")
    simulate_fleet(2, root, days=0.1, dt=1.0, manifest_options=FAST, rng=3)
    res = fleet_train(read_manifest(root / "manifest.csv"), root / "models", workers=1)
    assert [o.state for o in res.outcomes] == ["done", "done"], res.outcomes
    return root


@pytest.mark.slow
def test_simulate_refuses_an_existing_manifest(plant: Path, capsys) -> None:
    before = (plant / "manifest.csv").read_bytes()
    code, err, _ = _run(capsys, ["fleet", "simulate", "--valves", "2", "--out", str(plant)])
    assert code == 2 and len(err) == 1 and "manifest.csv: already exists" in err[0]
    assert "--force" in err[0] and (plant / "manifest.csv").read_bytes() == before


def test_report_refuses_an_existing_file_without_force(tmp_path: Path, capsys) -> None:
    out = tmp_path / "plant.png"
    out.write_bytes(b"a user's picture")
    code, err, _ = _run(capsys, ["fleet", "report", str(tmp_path), "--out", str(out)])
    assert code == 2 and len(err) == 1 and "already exists" in err[0] and "--force" in err[0]
    assert out.read_bytes() == b"a user's picture"


@pytest.mark.slow
def test_train_never_replaces_a_model_file_it_did_not_write(plant: Path, tmp_path, capsys):
    models = tmp_path / "models"
    models.mkdir()
    mine = b'{"a user\'s": "model"}'
    (models / "V001.json").write_bytes(mine)
    code, err, _ = _run(
        capsys, ["fleet", "train", str(plant / "manifest.csv"), "--out", str(models), "-q"]
    )
    assert code == 1 and (models / "V001.json").read_bytes() == mine
    assert any("V001.json: exists and was not written by fleet train" in e for e in err)
    assert (models / "V002.json").is_file()  # the other valve trained
    # --force re-runs every valve, and still leaves the foreign file alone
    code, err, _ = _run(
        capsys,
        ["fleet", "train", str(plant / "manifest.csv"), "--out", str(models), "--force", "-q"],
    )
    assert code == 1 and (models / "V001.json").read_bytes() == mine


@pytest.mark.slow
def test_train_replaces_its_own_model_and_refuses_it_once_changed(plant: Path, tmp_path, capsys):
    models = tmp_path / "models"
    shutil.copytree(plant / "models", models)
    argv = ["fleet", "train", str(plant / "manifest.csv"), "--out", str(models), "--force", "-q"]
    assert _run(capsys, argv)[0] == 0  # its own files: replaced
    doc = (models / "V002.json").read_text()
    (models / "V002.json").write_text(doc.replace('"n_sigmoids"', '"n_sigmoids" ', 1))
    code, err, _ = _run(capsys, argv)
    assert code == 1 and any("V002.json: exists and was not written" in e for e in err)


@pytest.mark.slow
def test_a_failing_training_removes_its_own_stale_model(plant: Path, tmp_path, capsys) -> None:
    models = tmp_path / "models"
    shutil.copytree(plant / "models", models)
    t = np.arange(40.0)
    pd.DataFrame(
        {"time_s": t, "pressure_kpa": 20 + 80 * (t % 7) / 7, "position": (t % 7) / 7}
    ).to_csv(tmp_path / "short.csv", index=False)
    (tmp_path / "m.csv").write_text("valve,path\nV001,short.csv\n")
    code, err, _ = _run(capsys, ["fleet", "train", str(tmp_path / "m.csv"), "--out", str(models)])
    assert code == 1 and any("failed: V001:" in e for e in err)
    assert not (models / "V001.json").exists()  # a model of older data is not current


def test_detect_refuses_the_models_folder_as_out(plant: Path, capsys) -> None:
    models = plant / "models"
    before = sorted(p.name for p in models.iterdir())
    for out in (str(models), str(models) + "/", str(models / ".")):
        code, err, _ = _run(
            capsys,
            ["fleet", "detect", str(plant / "manifest.csv"), "--models", str(models),
             "--out", out, "-q"],
        )  # fmt: skip
        assert code == 2 and len(err) == 1 and "--out" in err[0], err
    assert sorted(p.name for p in models.iterdir()) == before


def test_detect_never_replaces_results_it_did_not_write(plant: Path, tmp_path, capsys) -> None:
    out = tmp_path / "r"
    (out / "windows" / "valve=V001").mkdir(parents=True)
    (out / "windows" / "valve=V001" / "notes.txt").write_text("mine")
    (out / "summary.parquet").write_text("mine too")
    argv = ["fleet", "detect", str(plant / "manifest.csv"), "--models", str(plant / "models"),
            "-q", "--out", str(out)]  # fmt: skip
    for extra in ([], ["--force"]):
        code, err, _ = _run(capsys, [*argv, *extra])
        assert code == 2 and len(err) == 1, err
        assert "summary.parquet: exists and was not written by fleet detect" in err[0]
    assert (out / "summary.parquet").read_text() == "mine too"
    assert (out / "windows" / "valve=V001" / "notes.txt").read_text() == "mine"


@pytest.mark.slow
def test_detect_again_keeps_what_else_is_in_its_results(plant: Path, tmp_path, capsys) -> None:
    out = tmp_path / "r"
    argv = ["fleet", "detect", str(plant / "manifest.csv"), "--models", str(plant / "models"),
            "-q", "--out", str(out)]  # fmt: skip
    assert _run(capsys, argv)[0] == 0
    folder = out / "windows" / "valve=V001"
    (folder / "notes.txt").write_text("mine")
    (folder / ".part-0.parquet.abc123.tmp").write_text("left by an interrupted write")
    before = pd.read_parquet(folder / "part-0.parquet")
    code, err, _ = _run(capsys, [*argv, "--force"])  # every valve runs again
    assert code == 0, err
    assert (folder / "notes.txt").read_text() == "mine"
    assert not (folder / ".part-0.parquet.abc123.tmp").exists()
    pd.testing.assert_frame_equal(pd.read_parquet(folder / "part-0.parquet"), before)


@pytest.mark.parametrize("address", ["foo://bar", "tcp://host:99999", "tcp://a b:1"])
def test_a_scheduler_no_client_can_dial_is_one_line_at_once(
    plant: Path, tmp_path: Path, capsys, address: str
) -> None:
    t0 = time.monotonic()
    code, err, _ = _run(
        capsys,
        ["fleet", "train", str(plant / "manifest.csv"), "--out", str(tmp_path / "m"),
         "--scheduler", address, "-q"],
    )  # fmt: skip
    assert code == 2 and len(err) == 1 and "--scheduler" in err[0] and address in err[0]
    assert time.monotonic() - t0 < 10  # no connect timeout waited out
    assert not (tmp_path / "m").exists()


def test_a_nul_in_a_manifest_is_one_line(tmp_path: Path, capsys) -> None:
    (tmp_path / "m.csv").write_bytes(b"valve,path\nV1,a\x00.csv\n")
    code, err, _ = _run(capsys, ["fleet", "train", str(tmp_path / "m.csv"), "--out", "x"])
    assert code == 2 and len(err) == 1 and "m.csv:2:" in err[0] and "NUL" in err[0]


def test_a_100_mb_line_in_a_manifest_is_one_line(tmp_path: Path, capsys) -> None:
    with open(tmp_path / "m.csv", "w") as fh:
        fh.write("valve,path\nV1,")
        fh.write("a" * (100 * 2**20))
        fh.write("\n")
    code, err, _ = _run(capsys, ["fleet", "train", str(tmp_path / "m.csv"), "--out", "x"])
    assert code == 2 and len(err) == 1 and "m.csv" in err[0], err[:1]
    assert len(err[0]) < 300


def test_a_manifest_that_is_not_a_regular_file_is_one_line(tmp_path: Path, capsys) -> None:
    code, err, _ = _run(capsys, ["fleet", "train", "/dev/zero", "--out", str(tmp_path / "x")])
    assert code == 2 and len(err) == 1 and "/dev/zero" in err[0] and "regular file" in err[0]


# Every process of the command (its workers too) writes the window tables slowly: the
# table is written, the path put in a file, then the write waits inside its temporary.
_SLOW_PARTS = """
import os, time
if os.environ.get("SLOW_PARTS_MARK"):
    import pandas as pd
    real = pd.DataFrame.to_parquet
    def slow(self, path, *a, **k):
        out = real(self, path, *a, **k)
        if ".part-0.parquet." in str(path):
            with open(os.environ["SLOW_PARTS_MARK"], "a") as fh:
                fh.write(str(path) + "\\n")
            for _ in range(600):  # Python at work (a signal is handled between steps)
                time.sleep(0.1)
        return out
    pd.DataFrame.to_parquet = slow
"""


@pytest.mark.parametrize(
    ("whom", "sig"),
    [("command", signal.SIGTERM), ("group", signal.SIGTERM), ("group", signal.SIGINT)],
)
@pytest.mark.slow
def test_a_signal_during_fleet_detect_leaves_whole_files_and_no_temporary(
    plant: Path, tmp_path: Path, whom: str, sig: int
) -> None:
    """SIGTERM to the command, or SIGTERM / SIGINT to its whole process group (a service
    manager, Ctrl-C), while a worker is inside a window table's temporary: the command
    ends at once with one line and a non-zero status, and leaves only whole files."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(_SLOW_PARTS)
    mark, out = tmp_path / "writing", tmp_path / "res"
    env = {**os.environ, "PYTHONPATH": f"{site}{os.pathsep}{SRC}", "SLOW_PARTS_MARK": str(mark)}
    argv = ["fleet", "detect", str(plant / "manifest.csv"), "--models", str(plant / "models")]
    code = (  # Ctrl-C raises KeyboardInterrupt, as in a terminal (even if ignored here)
        "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from valvewatch.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "-q", *argv, "--out", str(out), "--workers", "2"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        start_new_session=True,
    )  # fmt: skip
    try:
        t_end = time.monotonic() + 120
        while not (mark.exists() and mark.read_text().count("\n") >= 1):
            assert proc.poll() is None and time.monotonic() < t_end, proc.stderr
            time.sleep(0.1)
        temp = Path(mark.read_text().splitlines()[0])
        assert temp.exists()  # a worker is inside the write
        t0 = time.monotonic()
        if whom == "command":
            proc.send_signal(sig)
        else:
            os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=40)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert time.monotonic() - t0 < 30  # not the 60 s the write would have taken
    assert proc.returncode == (130 if sig == signal.SIGINT else 128 + signal.SIGTERM), err
    assert len(err.strip().splitlines()) == 1, err
    assert err.strip() in ("valvewatch: terminated", "valvewatch: interrupted"), err
    left = [p for p in out.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]
    assert left == []
    for part in out.rglob("part-0.parquet"):  # what is there is whole
        assert len(pd.read_parquet(part)) > 0
