"""``valvewatch benchmark damadics``: the table, the JSON, the figure, the refusals."""

import json

import pytest

from valvewatch.cli import _benchmark, main
from valvewatch.evaluation import benchmark_damadics, find_scenario

SUBSET = [find_scenario("f18-abrupt-0.5"), find_scenario("f16-abrupt-0.25")]


@pytest.fixture
def subset(monkeypatch):
    def run(*args, **kwargs):
        return benchmark_damadics(*args, scenarios=SUBSET, **kwargs)

    monkeypatch.setattr(_benchmark, "benchmark_damadics", run)


@pytest.mark.slow
def test_table_and_progress(subset, capsys):
    assert main(["benchmark", "damadics", "--seed", "1"]) == 0
    cap = capsys.readouterr()
    lines = cap.out.strip().splitlines()
    assert lines[0].startswith("DAMADICS Step I on actuator A3 (simulated), seed 1")
    assert lines[2].split()[:3] == ["f18", "abrupt", "0.5"]
    assert lines[3].split()[:3] == ["f16", "abrupt", "0.25"]
    assert "of 2 detected" in lines[-1]
    assert "[1/2] f18-abrupt-0.5" in cap.err and "[2/2] f16-abrupt-0.25" in cap.err


@pytest.mark.slow
def test_json(subset, capsys):
    assert main(["benchmark", "damadics", "--json", "--actuator", "a3", "-q"]) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["actuator"] == "A3" and len(d["scenarios"]) == 2
    assert d["scenarios"][0]["fault"] == "f18" and d["scenarios"][0]["detected"] is True
    assert cap.err == ""


@pytest.mark.slow
def test_figure(tmp_path, capsys):
    out = tmp_path / "f18.png"
    argv = ["benchmark", "damadics", "--plot-scenario", "f18-abrupt-0.5", "--out", str(out)]
    assert main([*argv, "--json"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(capsys.readouterr().out)["scenario"] == "f18-abrupt-0.5"
    assert main(argv) == 2  # exists: refused without --force
    assert "exists" in capsys.readouterr().err
    assert not [p for p in tmp_path.iterdir() if p.name != "f18.png"]  # no temporary left


@pytest.mark.parametrize(
    ("argv", "word"),
    [
        (["--plot-scenario", "f3-abrupt-0.5", "--out", "x.png"], "f3-abrupt-0.5"),
        (["--plot-scenario", "f18-abrupt-0.5"], "--out"),
        (["--out", "x.png"], "--plot-scenario"),
        (["--actuator", "A9"], "--actuator"),
        (["--false-alarm-rate", "2"], "--false-alarm-rate"),
    ],
)
def test_refusals_are_one_line(argv, word, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["benchmark", "damadics", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and word in err
    assert not list(tmp_path.iterdir())


def test_record_writes_a_healthy_dgen_record_once(tmp_path, capsys) -> None:
    out = tmp_path / "dam.csv"
    argv = ["benchmark", "damadics", "--record", str(out), "--samples", "400", "--seed", "1"]
    assert main(argv) == 0
    lines = out.read_text("utf-8").splitlines()
    assert lines[0] == "t_s,CV,X,F,P1,P2" and len(lines) == 401
    rows = [[float(v) for v in ln.split(",")] for ln in lines[1:]]
    assert [r[0] for r in rows] == list(range(400))  # 1 s
    assert all(0.0 <= v <= 1.0 for r in rows for v in r[1:])  # normalised
    capsys.readouterr()
    assert main(argv) == 2  # never overwritten unasked
    assert "already exists" in capsys.readouterr().err
    assert main([*argv, "--force", "--seed", "2"]) == 0
    assert out.read_text("utf-8").splitlines()[1:] != lines[1:]  # another noise seed
