"""`valvewatch reproduce` through main([...])."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import simulate

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    g = np.random.default_rng(1)
    u, uv = band_limited_uniform(3000, rng=g), band_limited_uniform(2000, rng=g)
    y, yv = simulate(u, noise_std=0.002, rng=g), simulate(uv, noise_std=0.002, rng=g)
    m = NarxPredictor(n_sigmoids=6, n_starts=1, analysis=False, rng=0).fit(u, y, uv, yv)
    return str(m.save(tmp_path_factory.mktemp("m") / "model.json"))


@pytest.mark.slow  # trains the predictor with the cross-validation sweep
def test_table1_trains_the_predictor_and_prints_the_table(capsys):
    assert main(["reproduce", "table1", "--trials", "40", "--seed", "2"]) == 0
    cap = capsys.readouterr()
    for text in (
        "friction 5 % -> 10 %",
        "-5 kPa input offset",
        "-8 kPa input offset",
        "sigmoid classifier",
        "one-class",
        "paper",
        "Wilson",
    ):
        assert text in cap.out
    assert "training the predictor" in cap.err  # progress on stderr


@pytest.mark.slow
def test_table1_json_schema(model_file, capsys, tmp_path):
    out = tmp_path / "t1.json"
    args = [
        "-q",
        "reproduce",
        "table1",
        "--model",
        model_file,
        "--trials",
        "100",
        "--seed",
        "5",
        "--json",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert json.loads(out.read_text()) == d
    assert d["seed"] == 5
    assert len(d["rows"]) == 3
    for row in d["rows"]:
        assert {
            "fault",
            "trials",
            "success_rate",
            "one_class_success_rate",
            "paper_success_rate",
            "success_rate_interval",
        } <= set(row)
        assert row["trials"] == 100
        assert row["success_rate"] >= 0.95 and row["one_class_success_rate"] >= 0.95
    assert d["setup"]["noise_std"] == 0.002 and d["setup"]["warmup"] == 50
    assert main(args) == 2  # the JSON file exists now
    assert "already exists" in capsys.readouterr().err


def test_small_faults_json(model_file, capsys):
    args = [
        "-q",
        "reproduce",
        "small-faults",
        "--model",
        model_file,
        "--trials",
        "200",
        "--healthy-windows",
        "2000",
        "--calibration-windows",
        "1000",
        "--json",
    ]
    assert main(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert [r["fault"] for r in d["rows"]] == [
        "friction 5 % -> 6 %",
        "-1 kPa input offset",
        "-2 kPa input offset",
    ]
    assert d["false_alarm_check"]["healthy_windows"] == 2000
    assert d["false_alarm_check"]["target"] == 0.01
    assert d["rows"][2]["detection_rate"] >= 0.95


def test_figures_are_written_as_png(model_file, capsys, tmp_path):
    f3, f5 = tmp_path / "f3.png", tmp_path / "f5.png"
    assert main(["-q", "reproduce", "fig3", "--model", model_file, "--out", str(f3)]) == 0
    assert (
        main(
            ["-q", "reproduce", "fig5", "--model", model_file, "--out", str(f5), "--samples", "300"]
        )
        == 0
    )
    for f in (f3, f5):
        assert f.read_bytes()[:8] == PNG and f.stat().st_size > 20_000
    assert "NRMSE" in capsys.readouterr().out
    assert main(["reproduce", "fig3", "--model", model_file, "--out", str(f3)]) == 2
    assert main(["reproduce", "fig5", "--model", model_file, "--out", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err
    assert "already exists" in err and "must end in .png" in err


def test_reproduce_usage_errors(capsys):
    assert main(["reproduce", "table1", "--trials", "15"]) == 2
    assert "even number" in capsys.readouterr().err
    assert main(["reproduce", "table2"]) == 2
    assert main(["reproduce", "table1", "--model", "missing.json"]) == 2
    assert "Traceback" not in capsys.readouterr().err
