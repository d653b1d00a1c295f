"""`train` refuses what cannot give a useful predictor and warns when the fit is poor."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.pipeline import training_minimum
from valvewatch.valve import simulate

QUICK = ["--sigmoids", "0", "--starts", "1"]


def _write(path, u, y, dt=0.1):
    t = np.arange(len(u)) * dt
    pd.DataFrame({"time_s": t, "pressure_kpa": 20 + 80 * np.asarray(u), "position": y}).to_csv(
        path, index=False
    )
    return str(path)


def _healthy(n, seed):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    return u, simulate(u, noise_std=0.002, rng=g)


def test_the_minimum_follows_the_network_and_the_false_alarm_rate():
    m = training_minimum(calibration="conformal")
    assert (m.parameters, m.train_samples, m.val_samples, m.calibration_windows) == (
        51, 510, 258, 99,
    )  # fmt: skip
    assert m.total(0.25) == 1032
    small = training_minimum(n_sigmoids=0, false_alarm_rate=0.05, calibration="conformal")
    assert (small.train_samples, small.val_samples, small.total(0.25)) == (160, 178, 712)
    # the tolerance rule (the default) models the residual over two windows of samples,
    # whatever the rate
    t = training_minimum()
    assert (t.train_samples, t.val_samples, t.calibration_windows, t.total(0.25)) == (
        510, 320, 161, 1280,
    )  # fmt: skip
    assert training_minimum(false_alarm_rate=0.05).val_samples == 320
    assert t.validation_suffices([(0, 320)]) and not t.validation_suffices([(0, 319)])
    assert t.validation_suffices([(0, 160), (200, 360)])
    assert training_minimum(na=2, nb=3, sigmoid_grid=(0, 4)).parameters == 1 + 5 + 4 * 7


def test_too_few_samples_is_exit_2_with_the_minimum(tmp_path, capsys):
    data = _write(tmp_path / "short.csv", *_healthy(600, 1))
    out = tmp_path / "m.json"
    assert main(["-q", "train", data, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
    assert f"{data}: too few samples to train on: 600 samples;" in err
    # the orders are searched: the largest candidate (na 2, nb 4, n_du 1) sets the minimum
    assert "at least 1160 samples (10 per parameter of the largest network tried, 116 " in err
    assert "320 contiguous samples (two windows of 160 samples to model the healthy" in err
    assert "a record of at least 1547 samples (9.7 windows)" in err


@pytest.mark.slow
def test_the_minimum_is_exact(tmp_path, capsys):
    """At a 5 % rate and no sigmoid units: 712 samples train, 711 do not."""
    u, y = _healthy(712, 2)
    ok = _write(tmp_path / "ok.csv", u, y)
    short = _write(tmp_path / "short.csv", u[:711], y[:711])
    args = [*QUICK, "--false-alarm-rate", "0.05", "--calibration", "conformal"]
    assert main(["-q", "train", short, "--out", str(tmp_path / "a.json"), *args]) == 2
    assert "at least 712 samples" in capsys.readouterr().err
    assert main(["-q", "train", ok, "--out", str(tmp_path / "b.json"), *args]) == 0
    doc = json.loads((tmp_path / "b.json").read_text())
    assert doc["detector"]["rule"] == "one-class"


def test_a_short_validation_file_is_refused_in_windows(tmp_path, capsys):
    data = _write(tmp_path / "train.csv", *_healthy(1200, 3))
    val = _write(tmp_path / "val.csv", *_healthy(200, 4))
    argv = ["-q", "train", data, "--validation", val, "--out", str(tmp_path / "m.json"), *QUICK]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert (
        f"200 validation samples in {val} (longest contiguous piece 200, 41 windows of 160)" in err
    )


@pytest.mark.parametrize("which", ["input", "output"])
def test_a_constant_signal_is_refused(tmp_path, capsys, which):
    u, y = _healthy(1600, 5)
    if which == "input":
        u = np.full_like(u, 0.375)  # 50 kPa
    else:
        y = np.full_like(y, 0.4)
    data = _write(tmp_path / "c.csv", u, y)
    out = tmp_path / "m.json"
    assert main(["-q", "train", data, "--out", str(out), *QUICK]) == 2
    err = capsys.readouterr().err
    expected = (
        "input 'pressure_kpa' is constant (50 kPa)"
        if which == "input"
        else ("output 'position' is constant (0.4 fraction)")
    )
    assert f"{data}: the {expected} over the 1200 samples" in err
    assert "without excitation" in err and not out.exists()


@pytest.mark.parametrize("kind", ["noise", "unrelated"])
@pytest.mark.slow
def test_an_output_unrelated_to_the_input_warns_loudly(tmp_path, capsys, kind):
    g = np.random.default_rng(6)
    u = band_limited_uniform(2000, rng=g)
    if kind == "noise":
        y = g.uniform(0.2, 0.8, size=u.size)
    else:  # the position of another valve driven by another input
        y = simulate(band_limited_uniform(2000, rng=g), noise_std=0.002, rng=g)
    data = _write(tmp_path / "n.csv", u, y)
    out = tmp_path / "m.json"
    assert main(["-q", "train", data, "--out", str(out), *QUICK]) == 0
    err = capsys.readouterr().err
    assert f"WARNING: {data}: the model explains little of the validation output" in err
    assert "(below 20 %)" in err
    check = json.loads(out.read_text())["training"]["data_check"]
    assert check["validation_free_run_fit_pct"] < 20 and check["warning"].startswith("the model")


def test_a_healthy_record_trains_without_a_warning(tmp_path, capsys):
    data = _write(tmp_path / "h.csv", *_healthy(1600, 7))
    out = tmp_path / "m.json"
    assert main(["-q", "train", data, "--out", str(out), *QUICK]) == 0
    assert "WARNING" not in capsys.readouterr().err
    check = json.loads(out.read_text())["training"]["data_check"]
    assert check["validation_free_run_fit_pct"] > 90 and check["warning"] is None
