"""--extra-input-col: train a multi-input predictor from a file, remember the extra columns
in the model, use them in predict and detect by default, and refuse a record without them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import ValveModel, load_model

FLAGS = [
    "--input-col", "CV_pct", "--output-col", "X_pct", "--time-col", "t_s",
    "--input-range", "0,100", "--output-range", "0,100",
]  # fmt: skip
FAST = ["--sigmoid-grid", "0,4", "--starts", "1", "--na", "1", "--nb", "1", "--nk", "1",
        "--n-du", "0", "-q"]  # fmt: skip


def _record(path: Path, seed: int, n: int) -> Path:
    """A plant whose position depends on the demand and on a supply pressure (kPa)."""
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    v = band_limited_uniform(n, rng=g)
    x = np.empty(n)
    x[0] = 0.5
    for k in range(1, n):
        z = 0.7 * (x[k - 1] - 0.5) + 0.6 * (u[k - 1] - 0.5) + 0.6 * (v[k - 1] - 0.5)
        x[k] = 0.5 + 0.4 * np.tanh(2.5 * z)
    y = x + 0.002 * g.standard_normal(n)
    frame = pd.DataFrame(
        {"t_s": np.arange(n) * 1.0, "CV_pct": 100 * u, "Ps_kPa": 200 + 200 * v, "X_pct": 100 * y}
    )
    frame.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def plant(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("multi")
    train, new = _record(d / "train.csv", 1, 3000), _record(d / "new.csv", 2, 1600)
    model, single = d / "model.json", d / "single.json"
    assert main(["train", str(train), "--out", str(model), *FLAGS, *FAST,
                 "--extra-input-col", "Ps_kPa"]) == 0  # fmt: skip
    assert main(["train", str(train), "--out", str(single), *FLAGS, *FAST]) == 0
    return {"train": train, "new": new, "model": model, "single": single, "dir": d}


def _fit(capsys: pytest.CaptureFixture[str], argv: list[str]) -> float:
    assert main(argv) == 0
    out = capsys.readouterr().out
    return float(out.split("free-run fit ")[1].split(" %")[0])


@pytest.mark.slow
def test_model_file_stores_the_extra_input_and_model_info_reports_it(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    doc = json.loads(plant["model"].read_text())
    assert doc["format_version"] == 4
    assert doc["orders"]["extra_inputs"] == [{"nb": 1, "nk": 1}]
    (e,) = doc["data"]["extra_inputs"]
    assert e["column"] == "Ps_kPa" and e["name"] == "Ps_kPa" and e["unit"] == "kPa"
    assert e["range_given"] is False
    assert 200 <= e["range"][0] < 210 and 390 < e["range"][1] <= 400  # the training span
    single = json.loads(plant["single"].read_text())
    assert single["format_version"] == 3 and "extra_inputs" not in single["orders"]
    assert main(["model-info", str(plant["model"])]) == 0
    text = capsys.readouterr().out
    assert "input 2 column 'Ps_kPa'" in text and "u2 nb=1 nk=1" in text
    assert main(["model-info", str(plant["model"]), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert facts["network"]["extra_inputs"] == [{"nb": 1, "nk": 1}]
    assert facts["data_mapping"]["extra_inputs"][0]["name"] == "Ps_kPa"


@pytest.mark.slow
def test_predict_uses_the_stored_extra_input_and_beats_the_single_input_model(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    out = plant["dir"] / "p.csv"
    multi = _fit(capsys, ["predict", str(plant["model"]), str(plant["new"]), "--out", str(out),
                          "--force"])  # fmt: skip
    single = _fit(capsys, ["predict", str(plant["single"]), str(plant["new"]), "--out",
                           str(out), "--force"])  # fmt: skip
    assert multi > 98.0 > 60.0 > single
    # the stored column by name equals the same column given by flag, and by position
    again = _fit(capsys, ["predict", str(plant["model"]), str(plant["new"]), "--out", str(out),
                          "--force", "--extra-input-col", "2"])  # fmt: skip
    assert again == multi


def test_detect_uses_the_extra_input_and_flags_a_healthy_record_rarely(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["detect", str(plant["model"]), str(plant["new"]), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["windows"] == 10
    assert out["summary"]["faulty"] <= 1


def test_detect_on_a_record_without_the_extra_column_is_a_one_line_error(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    frame = pd.read_csv(plant["new"]).drop(columns=["Ps_kPa"])
    bare = plant["dir"] / "bare.csv"
    frame.to_csv(bare, index=False)
    assert main(["detect", str(plant["model"]), str(bare)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(bare) in err and "'Ps_kPa'" in err and "--extra-input-col" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--extra-input-col", "Ps_kPa"], "single-input model"),
        (["--extra-input-range", "0,1"], "single-input model"),
    ],
)
def test_extra_inputs_for_a_single_input_model_are_refused(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str], argv: list[str], words: str
) -> None:
    assert main(["detect", str(plant["single"]), str(plant["new"]), *argv]) == 2
    assert words in capsys.readouterr().err


def test_train_refuses_bad_extra_columns(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "m.json"
    cases = [
        (["--extra-input-col", "nope"], "no column 'nope' for --extra-input-col"),
        (["--extra-input-col", "X_pct"], "output"),
        (["--extra-input-col", "Ps_kPa", "--extra-input-range", "0,300"], "--extra-input-range"),
        (["--extra-input-col", "Ps_kPa,Ps_kPa"], "twice"),
    ]
    for argv, words in cases:
        rc = main(["train", str(plant["train"]), "--out", str(out), *FLAGS, *FAST, *argv])
        assert rc == 2
        err = capsys.readouterr().err
        assert words in err
        assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_model_file_of_the_cli_round_trips(plant: dict[str, Path]) -> None:
    m = load_model(plant["model"])
    vm = ValveModel.load(plant["model"])
    assert m.n_extra_inputs_ == 1
    assert vm.data_mapping is not None and vm.data_mapping.extra_inputs[0].column == "Ps_kPa"
