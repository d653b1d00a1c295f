"""`valvewatch demo`: the whole job into a folder."""

from __future__ import annotations

import json

import pytest

from valvewatch.cli import main


@pytest.mark.slow  # the whole job, training included
def test_demo_writes_everything_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--trials", "40", "--seed", "1"]) == 0
    cap = capsys.readouterr()
    assert "Table 1" in cap.out and "Small faults" in cap.out
    assert "[6/6]" in cap.err
    names = {p.name for p in out.iterdir()}
    for n in (
        "model.json",
        "summary.json",
        "fig3.png",
        "fig5.png",
        "roc-small-faults.png",
        "residual-healthy.png",
        "residual-friction.png",
        "record-friction.csv",
    ):
        assert n in names
    s = json.loads((out / "summary.json").read_text())
    assert s["seed"] == 1
    assert s["detector"]["rule"] == "one-class"
    assert s["detection"]["healthy"]["summary"]["faulty"] <= 1
    assert s["detection"]["friction"]["faulty_windows_after_160_s"] == 10
    assert s["detection"]["friction"]["faulty_windows_before_160_s"] <= 1
    assert len(s["table1"]["rows"]) == 3
    # the folder's model works with detect
    assert (
        main(["-q", "detect", str(out / "model.json"), str(out / "record-offset.csv"), "--json"])
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["faulty"] >= 9
    assert main(["demo", "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err
