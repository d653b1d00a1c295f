"""`valvewatch train` and `valvewatch predict` through main([...])."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.metrics import nrmse
from valvewatch.model import load_model


@pytest.fixture(scope="module")
def records(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("records")
    paths = {}
    for name, seed in (("train", 1), ("test", 3)):
        p = d / f"{name}.csv"
        rc = main(
            ["-q", "simulate", "--out", str(p), "--samples", "1600", "--seed", str(seed),
             "--noise-std", "0.002"]
        )  # fmt: skip
        assert rc == 0
        paths[name] = p
    return paths


@pytest.fixture(scope="module")
def trained(records, tmp_path_factory) -> Path:
    model = tmp_path_factory.mktemp("model") / "valve.json"
    rc = main(
        ["train", str(records["train"]), "--out", str(model), "--sigmoid-grid", "0,4,8",
         "--starts", "2", "--seed", "0", "--false-alarm-rate", "0.02"]
    )  # fmt: skip
    assert rc == 0
    return model


@pytest.mark.slow
def test_train_prints_table_curve_and_fit(records, tmp_path, capsys) -> None:
    model = tmp_path / "m.json"
    rc = main(
        ["-v", "train", str(records["train"]), "--out", str(model), "--sigmoid-grid", "0,3",
         "--starts", "1", "--average", "1"]
    )  # fmt: skip
    assert rc == 0
    cap = capsys.readouterr()
    assert "linear" in cap.out and "dominant" in cap.out
    assert "train NRMSE" in cap.out and "<- chosen" in cap.out
    assert "chosen N =" in cap.out and "validation: free-run fit" in cap.out
    assert "held out for validation" in cap.err  # progress on stderr
    assert "N =  3" in cap.err
    doc = json.loads(model.read_text())
    assert doc["format_version"] == 3  # with its data mapping
    assert [p[0] for p in doc["cv_curve"]] == [0, 3]
    assert doc["training"]["false_alarm_rate"] == 0.01
    assert doc["training"]["n_train"] == 1200  # the last 25 % is held out


@pytest.mark.slow
def test_train_stores_options_and_model_predicts(trained, records, tmp_path, capsys) -> None:
    m = load_model(trained)
    assert m.fit_result_ is not None
    assert m.fit_result_.notes["false_alarm_rate"] == 0.02
    assert m.fit_result_.notes["output_map"] == {"low": 0.0, "high": 1.0, "unit": "fraction"}
    out = tmp_path / "pred.csv"
    assert main(["predict", str(trained), str(records["test"]), "--out", str(out)]) == 0
    df = pd.read_csv(out)
    src = pd.read_csv(records["test"])
    assert list(df.columns) == [*src.columns, "predicted"]
    y = src["position"].to_numpy()
    u = (src["pressure_kpa"].to_numpy() - 20) / 80
    lag = m.max_lag_  # train chose the orders; the first lag samples start the recurrence
    np.testing.assert_allclose(df["predicted"], m.predict(u, y_init=y[:lag]), atol=1e-9)
    assert nrmse(y[lag:], df["predicted"].to_numpy()[lag:]) < 0.05  # the predicted samples
    assert "free-run fit" in capsys.readouterr().out


@pytest.mark.slow
def test_predict_in_output_units(trained, records, tmp_path) -> None:
    src = pd.read_csv(records["test"])
    pct = src.assign(position=100 * src["position"])
    p = tmp_path / "pct.csv"
    pct.to_csv(p, index=False)
    out = tmp_path / "pred.csv"
    rc = main(["predict", str(trained), str(p), "--out", str(out), "--output-range", "0,100"])
    assert rc == 0
    df = pd.read_csv(out)
    ref = pd.read_csv(records["test"])
    m = load_model(trained)
    u = (ref["pressure_kpa"].to_numpy() - 20) / 80
    want = 100 * m.predict(u, y_init=ref["position"].to_numpy()[: m.max_lag_])
    np.testing.assert_allclose(df["predicted"], want, atol=1e-6)


@pytest.mark.slow
def test_validation_file_and_fixed_size(records, tmp_path) -> None:
    model = tmp_path / "m.json"
    rc = main(
        ["-q", "train", str(records["train"]), "--out", str(model), "--validation",
         str(records["test"]), "--sigmoids", "3", "--starts", "1", "--na", "1", "--nb", "2"]
    )  # fmt: skip
    assert rc == 0
    m = load_model(model)
    assert m.n_sigmoids_ == 3
    assert m.orders_.nb == 2
    assert m.fit_result_ is not None
    assert m.fit_result_.n_train == 1600
    assert m.fit_result_.notes["validation_data"] == str(records["test"])


def test_bad_inputs_give_one_line_and_exit_2(trained, records, tmp_path, capsys) -> None:
    out = tmp_path / "p.csv"
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something-else"}')
    cases = [
        ["predict", str(bad), str(records["test"]), "--out", str(out)],
        ["predict", str(tmp_path / "none.json"), str(records["test"]), "--out", str(out)],
        ["predict", str(trained), str(tmp_path / "none.csv"), "--out", str(out)],
        ["train", str(records["train"]), "--out", str(trained)],  # exists, no --force
        ["train", str(records["train"]), "--out", str(tmp_path / "m.txt")],
        ["train", str(records["train"]), "--out", str(tmp_path / "m.json"), "--sigmoids", "x"],
        ["train", str(records["train"]), "--out", str(tmp_path / "m.json"), "--output-col", "zz"],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1, (argv, err)
        assert "Traceback" not in err[0]


@pytest.mark.slow
def test_train_on_damadics_beats_linear(damadics, tmp_path) -> None:
    first = tmp_path / "first.csv"
    pd.read_csv(damadics / "OneHourTestData_ExampleII.csv").iloc[:1800].to_csv(first, index=False)
    model = tmp_path / "d.json"
    opts = ["--input-col", "LC74_20CV_pct", "--output-col", "LC74_20X_pct", "--time-col",
            "t_s", "--input-range", "0,100", "--output-range", "0,100"]  # fmt: skip
    rc = main(["-q", "train", str(first), "--out", str(model), "--sigmoid-grid", "0,4", *opts])
    assert rc == 0
    m = load_model(model)
    assert m.cv_curve_[1][2] < m.cv_curve_[0][2]  # sigmoids beat the linear model
    assert m.fit_result_ is not None and m.fit_result_.stable


@pytest.mark.slow
def test_train_warns_when_no_start_is_stable(records, tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setattr("valvewatch.model._fit.probe_stable", lambda *a, **k: False)
    out = tmp_path / "m.json"
    argv = ["-q", "train", str(records["train"]), "--out", str(out), "--sigmoids", "2",
            "--starts", "1"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "warning: no initialisation passed the stability check" in text
    fr = load_model(out).fit_result_
    assert fr is not None and fr.stable is False


@pytest.mark.slow
def test_average_option_reaches_the_estimator(records, tmp_path, capsys) -> None:
    out = tmp_path / "avg.json"
    argv = ["-q", "train", str(records["train"]), "--out", str(out), "--sigmoids", "2",
            "--starts", "3", "--average", "3"]  # fmt: skip
    assert main(argv) == 0
    m = load_model(out)
    assert m.n_average == 3
    assert m.fit_result_ is not None
    assert 1 <= m.fit_result_.n_members <= 3
    assert main(["-q", "train", str(records["train"]), "--out", str(tmp_path / "b.json"),
                 "--average", "0"]) == 2  # fmt: skip
    assert "--average" in capsys.readouterr().err


@pytest.mark.slow
def test_train_warns_about_a_short_record(records, tmp_path, capsys) -> None:
    out = tmp_path / "short.json"
    argv = ["-q", "train", str(records["train"]), "--out", str(out), "--sigmoids", "0",
            "--starts", "1", "--end", "128"]  # fmt: skip
    assert main(argv) == 0  # at the minimum (1280 samples), below the advised 1000 to train
    assert "warning: only 960 training samples" in capsys.readouterr().err
    assert main(["-q", "train", str(records["train"]), "--out", str(tmp_path / "long.json"),
                 "--validation", str(records["test"]), "--sigmoids", "0",
                 "--starts", "1"]) == 0  # fmt: skip
    assert "warning: only" not in capsys.readouterr().err  # all 1600 samples train
