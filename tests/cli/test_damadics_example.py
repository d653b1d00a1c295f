"""The worked example of docs/real-data.md on the DAMADICS record, through main([...])."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io

from valvewatch.cli import main
from valvewatch.metrics import fit_percent

OPTS = ["--time-col", "0", "--input-col", "5", "--output-col", "6", "--input-range", "0,100",
        "--output-range", "0,100"]  # fmt: skip


@pytest.fixture(scope="module")
def example(damadics, tmp_path_factory) -> dict[str, Path]:
    mat = damadics / "OneHourTestData_ExampleII.mat"
    d = tmp_path_factory.mktemp("damadics")
    model = d / "lublin.json"
    argv = ["-q", "train", str(mat), "--end", "1800", "--out", str(model), *OPTS,
            "--na", "1", "--nb", "4", "--nk", "0", "--n-du", "0", "--selection", "nrmse",
            "--average", "1"]  # fmt: skip
    assert main(argv) == 0
    m = scipy.io.loadmat(mat)["OneHourTestData_ExampleII"]
    t, cv, x = m[0], m[5], m[6]
    bias = d / "lublin-bias.csv"
    pd.DataFrame({"t_s": t, "CV": cv, "X": np.where(t >= 2700, x + 2.0, x)}).to_csv(
        bias, index=False
    )
    return {"model": model, "bias": bias, "dir": d, "mat": mat}


def _detect(capsys, *argv: str) -> dict:
    capsys.readouterr()
    assert main(["-q", "detect", *argv, "--start", "1800", "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_second_half_is_predicted_far_better_than_arx(example, capsys) -> None:
    pred = example["dir"] / "pred.csv"
    capsys.readouterr()
    argv = ["-q", "predict", str(example["model"]), str(example["mat"]), "--start", "1800", *OPTS,
            "--out", str(pred)]  # fmt: skip
    assert main(argv) == 0
    out = pd.read_csv(pred)
    y, yhat = out["6"].to_numpy()[3:], out["predicted"].to_numpy()[3:]
    fit = fit_percent(y, yhat)
    assert fit > 70.0  # a linear ARX(1,1) run free reaches about 51 %


@pytest.mark.slow
def test_healthy_half_hour_is_normal_and_an_injected_bias_is_found(example, capsys) -> None:
    healthy = _detect(capsys, str(example["model"]), str(example["mat"]), *OPTS)
    assert healthy["summary"]["windows"] == 11
    assert healthy["summary"]["faulty"] <= 1
    o2 = ["--time-col", "t_s", "--input-col", "CV", "--output-col", "X", "--input-range",
          "0,100", "--output-range", "0,100"]  # fmt: skip
    faulty = _detect(capsys, str(example["model"]), str(example["bias"]), *o2)
    verdicts = [w["faulty"] for w in faulty["windows"]]
    assert not any(verdicts[:5]) and all(verdicts[6:])  # the bias starts in window 6
    for h, f in zip(healthy["windows"], faulty["windows"], strict=True):
        assert h["energy_input"] == pytest.approx(f["energy_input"])
