"""``valvewatch benchmark damadics --isolation``: the table, the JSON, the refusals."""

import json

import pytest

from valvewatch.cli import _damadics_isolation, main
from valvewatch.evaluation import find_scenario, isolate_damadics
from valvewatch.evaluation.damadics._signatures import training_scenarios

SUBSET = [find_scenario("f18-abrupt-0.5"), find_scenario("f14-abrupt-0.25")]
TRAINING = [s for s in training_scenarios() if s.fault in ("f1", "f18") and s.strength >= 0.8]


@pytest.fixture
def subset(monkeypatch):
    def run(*args, **kwargs):
        return isolate_damadics(*args, scenarios=SUBSET, training=TRAINING, **kwargs)

    monkeypatch.setattr(_damadics_isolation, "isolate_damadics", run)


@pytest.mark.slow
def test_table_json_and_progress(subset, capsys):
    assert main(["benchmark", "damadics", "--isolation", "--seed", "1"]) == 0
    cap = capsys.readouterr()
    lines = cap.out.strip().splitlines()
    assert lines[0].startswith("DAMADICS Step I isolation on actuator A3 (simulated), seed 1")
    row = lines[2].split()
    assert row[:6] == ["f18", "abrupt", "0.5", "yes", "f18", "correct"]
    assert lines[3].split()[:6] == ["f14", "abrupt", "0.25", "no", "DGN0", "DGN0"]
    assert "DGN0 = {OK, f14}" in cap.out and "f14: changes only" in cap.out
    assert "confusion" in cap.out
    assert "[1/2] f18-abrupt-0.5" in cap.err and "training faults" in cap.err
    assert main(["benchmark", "damadics", "--isolation", "--json", "-q"]) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["seed"] == 0 and [r["fault"] for r in d["scenarios"]] == ["f18", "f14"]
    assert d["scenarios"][0]["verdict"] == "correct" and d["physical"] is None
    assert cap.err == ""


@pytest.mark.parametrize(
    ("argv", "word"),
    [
        (["--physical"], "--isolation"),
        (["--isolation", "--plot-scenario", "f18-abrupt-0.5", "--out", "x.png"], "--isolation"),
    ],
)
def test_refusals(argv, word, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["benchmark", "damadics", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and word in err
    assert not list(tmp_path.iterdir())
