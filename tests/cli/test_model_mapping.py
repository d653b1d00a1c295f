"""The model file remembers its valve: train stores the data mapping, detect and predict
use it by default, options override it field by field, model-info shows it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import DataMapping, ValveModel, load_model
from valvewatch.valve import simulate

DATA = Path(__file__).parents[1] / "model" / "data"
FLAGS = [
    "--input-col", "LC74_20CV_pct", "--output-col", "LC74_20X_pct", "--time-col", "t_s",
    "--input-range", "0,100", "--output-range", "0,100",
]  # fmt: skip


def _plant(path: Path, seed: int, n: int) -> Path:
    """A DAMADICS-like export: CV and X in %, time in s under its own name."""
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, dt=0.1, noise_std=0.002, rng=g)
    frame = pd.DataFrame(
        {"t_s": np.arange(n) * 0.1, "LC74_20CV_pct": 100 * u, "LC74_20X_pct": 100 * y}
    )
    frame.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def plant(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("plant")
    train, new = _plant(d / "train.csv", 1, 3000), _plant(d / "new.csv", 2, 1800)
    model = d / "model.json"
    rc = main(
        ["train", str(train), "--out", str(model), *FLAGS, "--sigmoid-grid", "0,2",
         "--starts", "1", "-q"]
    )  # fmt: skip
    assert rc == 0
    return {"train": train, "new": new, "model": model, "dir": d}


def _detect_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(["detect", *argv, "--json"]) == 0
    out: dict = json.loads(capsys.readouterr().out)
    return out


@pytest.mark.slow
def test_train_stores_the_mapping_as_a_section(plant: dict[str, Path]) -> None:
    doc = json.loads(plant["model"].read_text())
    assert doc["format_version"] == 3
    ro = doc["data"]["read_options"]
    assert ro["input_col"] == "LC74_20CV_pct" and ro["output_col"] == "LC74_20X_pct"
    assert ro["time_col"] == "t_s" and ro["dt"] == pytest.approx(0.1)
    assert ro["input_range"] == [0.0, 100.0] and ro["output_range"] == [0.0, 100.0]
    assert "start" not in ro and "end" not in ro
    assert doc["data"]["train"]["samples"] == 2250 and doc["data"]["validation"]["samples"] == 750
    vm = ValveModel.load(plant["model"])
    assert isinstance(vm.data_mapping, DataMapping)
    assert vm.data_mapping.input_unit == "%"


@pytest.mark.slow
def test_detect_needs_no_flags_and_equals_the_repeated_flags(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    bare = _detect_json(capsys, str(plant["model"]), str(plant["new"]))
    flagged = _detect_json(capsys, str(plant["model"]), str(plant["new"]), *FLAGS)
    assert bare["summary"]["windows"] == 11
    assert bare["windows"] == flagged["windows"]


def test_detect_uses_the_stored_input_range(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """Another input range than the stored one mis-scales the input: many more windows faulty."""
    bare = _detect_json(capsys, str(plant["model"]), str(plant["new"]))
    kpa = _detect_json(capsys, str(plant["model"]), str(plant["new"]), "--input-range=-50,150")
    assert kpa["summary"]["faulty"] > bare["summary"]["faulty"]
    assert bare["summary"]["faulty"] <= 3


def test_an_override_is_said_once(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(["detect", str(plant["model"]), str(plant["new"]), "--input-range", "0,99"])
    assert rc == 0
    err = capsys.readouterr().err
    assert err.count("overriding the data mapping") == 1
    assert "--input-range 0,99 (model: 0,100)" in err
    # the same value as stored is not an override
    assert main(["detect", str(plant["model"]), str(plant["new"]), "--input-range", "0,100"]) == 0
    assert "overriding" not in capsys.readouterr().err


def test_a_unit_override_drops_the_stored_range(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """--input-unit fraction alone means 0..1, not the stored 0..100 %: values above 1 fail."""
    rc = main(["detect", str(plant["model"]), str(plant["new"]), "--input-unit", "fraction"])
    assert rc == 2
    assert "outside 0..1" in capsys.readouterr().err


def test_predict_uses_the_mapping(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    out = plant["dir"] / "pred.csv"
    assert (
        main(["predict", str(plant["model"]), str(plant["new"]), "--out", str(out), "--force"]) == 0
    )
    assert "fit" in capsys.readouterr().out
    frame = pd.read_csv(out)
    assert list(frame.columns)[:3] == ["t_s", "LC74_20CV_pct", "LC74_20X_pct"]
    assert 0 < frame["predicted"].max() <= 110  # in % of stroke, like the output column


def test_model_info_text_and_json(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["model-info", str(plant["model"])]) == 0
    text = capsys.readouterr().out
    assert "'LC74_20CV_pct'" in text and "0..100 %" in text and "sample time 0.1 s" in text
    assert "2250 samples of" in text and "tolerance rule" in text and "format 3" in text
    assert "from a model of 750 held-out samples and 8 reference fits" in text
    assert main(["model-info", str(plant["model"]), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    m = load_model(plant["model"])
    vm = ValveModel.load(plant["model"])
    assert facts["data_mapping"]["read_options"]["input_range"] == [0.0, 100.0]
    assert facts["network"]["n_sigmoids"] == m.n_sigmoids_
    assert facts["detector"]["threshold"] == vm.detector["threshold"]
    assert facts["detector"]["window"] == 160
    assert facts["fit"]["validation_nrmse"] == m.fit_result_.validation_nrmse


def test_an_old_file_without_a_mapping_behaves_as_before(
    plant: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    old = DATA / "model_v1_with_notes.json"
    assert ValveModel.load(old).data_mapping is None
    assert main(["detect", str(old), str(plant["new"])]) == 2  # no default column there
    assert "pressure_kpa" in capsys.readouterr().err
    with_flags = _detect_json(capsys, str(old), str(plant["new"]), *FLAGS)
    assert with_flags["summary"]["windows"] == 11
    assert main(["model-info", str(old)]) == 0
    assert "none stored" in capsys.readouterr().out


def test_the_mapped_file_round_trips(plant: dict[str, Path], tmp_path: Path) -> None:
    vm = ValveModel.load(plant["model"])
    vagain = ValveModel.load(vm.save(tmp_path / "again.json"))
    assert vagain.data_mapping == vm.data_mapping
    a = json.loads(plant["model"].read_text())
    b = json.loads((tmp_path / "again.json").read_text())
    assert a["data"] == b["data"] and a["weights"] == b["weights"]


def test_a_bad_stored_option_names_the_field(
    plant: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = json.loads(plant["model"].read_text())
    doc["data"]["read_options"]["resample"] = "cubic"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert main(["detect", str(bad), str(plant["new"])]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "data.read_options.resample" in err
    doc["data"]["read_options"]["dt"] = -1
    bad.write_text(json.dumps(doc))
    assert main(["model-info", str(bad)]) == 2
    assert "data.read_options.dt" in capsys.readouterr().err


@pytest.mark.slow
def test_date_times_of_the_training_record_are_stored(tmp_path: Path) -> None:
    g = np.random.default_rng(4)
    n = 1600
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, dt=1.0, noise_std=0.002, rng=g)
    stamps = pd.date_range("2024-03-01T06:00:00+01:00", periods=n, freq="1s")
    frame = pd.DataFrame(
        {"time": stamps.strftime("%Y-%m-%dT%H:%M:%S%z"), "pressure_kpa": 20 + 80 * u, "position": y}
    )
    frame.to_csv(tmp_path / "dated.csv", index=False)
    model = tmp_path / "dated.json"
    rc = main(
        ["train", str(tmp_path / "dated.csv"), "--out", str(model), "--sigmoids", "0",
         "--starts", "1", "-q"]
    )  # fmt: skip
    assert rc == 0
    m = ValveModel.load(model).data_mapping
    assert m is not None and m.train is not None and m.validation is not None
    assert m.train.samples == 1200 and m.read_options["dt"] == 1.0
    assert m.train.start_time == "2024-03-01T05:00:00+00:00"  # 06:00 +01:00, in UTC
    assert m.train.end_time == "2024-03-01T05:20:00+00:00"
    assert m.validation.start_time == "2024-03-01T05:20:00+00:00"


def test_help_says_where_the_defaults_come_from(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["detect", "--help"]) == 0
    assert "data mapping stored in the model" in capsys.readouterr().out


def test_the_stored_options_are_read_options_without_the_time_span() -> None:
    from dataclasses import fields

    from valvewatch.data import ReadOptions
    from valvewatch.model import MAPPED_OPTIONS

    names = {f.name for f in fields(ReadOptions)}
    assert set(MAPPED_OPTIONS) <= names - {"start", "end"}
    missing = names - {"start", "end"} - set(MAPPED_OPTIONS)
    assert not missing, (
        f"ReadOptions fields {sorted(missing)} are not in the model's data mapping: add each "
        "that describes the signals to valvewatch.model._mapping.MAPPED_OPTIONS"
    )
