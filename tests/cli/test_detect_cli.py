"""`valvewatch detect` through main([...]) with a trained model and simulated records."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.detection import SigmoidClassifier, calibrate_one_class_rule, detector_config
from valvewatch.evaluation import simulate_trials, trial_energies
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor, ValveModel, load_model
from valvewatch.valve import FaultSpec, simulate

NOISE = 0.002


def _record(path, u, y, dt=0.1, t=None):
    t = np.arange(u.size) * dt if t is None else t
    pd.DataFrame({"time_s": t, "pressure_kpa": 20 + 80 * u, "position": y}).to_csv(
        path, index=False
    )
    return str(path)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("detect")
    g = np.random.default_rng(0)
    u, uv, uc = (band_limited_uniform(n, rng=g) for n in (3000, 2000, 6000))
    y, yv, yc = (simulate(x, noise_std=NOISE, rng=g) for x in (u, uv, uc))
    model = NarxPredictor(n_sigmoids=6, n_starts=1, analysis=False, rng=0).fit(u, y, uv, yv)
    bare = d / "bare.json"
    model.save(bare)
    rule = calibrate_one_class_rule(model, uc, yc, false_alarm_rate=0.01)
    path = d / "model.json"
    ValveModel(model, detector=detector_config(rule, window=160, dt=0.1)).save(path)
    n, start = 1600, 800
    ur = band_limited_uniform(n, rng=g)
    healthy = _record(d / "healthy.csv", ur, simulate(ur, noise_std=NOISE, rng=g))
    yf = simulate(
        ur, faults=[FaultSpec("friction", 0.10, start_sample=start)], noise_std=NOISE, rng=g
    )
    faulty = _record(d / "faulty.csv", ur, yf)
    return {"model": str(path), "bare": str(bare), "healthy": healthy, "faulty": faulty, "dir": d}


def test_detect_prints_a_table_and_flags_the_faulty_half(files, capsys):
    assert main(["detect", files["model"], files["faulty"]]) == 0
    out = capsys.readouterr().out
    assert "one-class" in out and "calibrated to 1 % false alarms" in out
    lines = [ln for ln in out.splitlines() if ln.strip().endswith(("normal", "FAULTY"))]
    assert len(lines) == 10
    assert all(ln.endswith("normal") for ln in lines[:5])
    assert all(ln.endswith("FAULTY") for ln in lines[5:])
    assert "5 of 10 windows faulty" in out and "starts at 80.0 s" in out


def test_detect_json_has_the_contract_keys(files, capsys):
    assert main(["-q", "detect", files["model"], files["faulty"], "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == {"windows", "summary"}
    assert len(d["windows"]) == 10
    for w in d["windows"]:
        assert set(w) == {
            "start",
            "end",
            "energy_input",
            "energy_output",
            "energy_residual",
            "score",
            "faulty",
            "start_time",
            "end_time",
            "residual_rms_pct",
            "verdict",
        }
        assert w["verdict"] == ("faulty" if w["faulty"] else "normal")
        assert w["end"] - w["start"] == 160
        assert w["start_time"] == pytest.approx(0.1 * w["start"])
        assert w["end_time"] == pytest.approx(0.1 * w["end"])
        assert w["residual_rms_pct"] == pytest.approx(100 * np.sqrt(w["energy_residual"] / 160))
        assert w["score"] == pytest.approx(w["energy_residual"])
    s = d["summary"]
    assert s["windows"] == 10 and s["faulty"] == 5
    assert s["rule"] == "one-class" and s["window"] == 160 and s["step"] == 160
    assert s["first_faulty_start"] == 800 and s["first_faulty_time_s"] == pytest.approx(80.0)
    assert s["threshold"] == pytest.approx(ValveModel.load(files["model"]).detector["threshold"])


def test_fail_on_fault_sets_the_exit_status(files, capsys):
    assert main(["-q", "detect", files["model"], files["faulty"], "--fail-on-fault"]) == 1
    assert main(["-q", "detect", files["model"], files["healthy"], "--fail-on-fault"]) == 0
    out = capsys.readouterr().out
    assert "0 of 10 windows faulty" in out


def test_sliding_windows_and_restart_per_window(files, capsys):
    args = ["-q", "detect", files["model"], files["healthy"], "--json", "--step", "40"]
    assert main([*args, "--restart", "window"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["windows"] == (1600 - 160) // 40 + 1
    assert d["summary"]["restart"] == "window"
    assert [w["start"] for w in d["windows"][:3]] == [0, 40, 80]


def test_common_threshold_and_rule_file(files, capsys, tmp_path):
    args = ["-q", "detect", files["model"], files["faulty"], "--json"]
    assert main([*args, "--rule", "threshold", "--threshold", "1e9"]) == 0
    assert json.loads(capsys.readouterr().out)["summary"]["faulty"] == 0
    # the paper's classifier, trained with the API and saved as JSON
    model = load_model(files["model"])
    tr = simulate_trials(100, 100, FaultSpec("friction", 0.10), rng=4)
    clf = SigmoidClassifier().fit(trial_energies(model, tr), tr.faulty)
    rule_file = tmp_path / "clf.json"
    rule_file.write_text(json.dumps(clf.to_dict()))
    assert main([*args, "--rule-file", str(rule_file)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["rule"] == "classifier"
    assert [w["faulty"] for w in d["windows"]] == [False] * 5 + [True] * 5
    assert all(0 <= w["score"] <= 1 for w in d["windows"])


def test_segments_split_at_gaps(files, capsys, tmp_path):
    g = np.random.default_rng(9)
    u = band_limited_uniform(1000, rng=g)
    y = simulate(u, noise_std=NOISE, rng=g)
    t = np.arange(1000) * 0.1
    t[500:] += 60.0  # a one-minute gap after sample 499
    path = _record(tmp_path / "gap.csv", u, y, t=t)
    assert main(["-q", "detect", files["model"], path, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["segments"] == 2
    # indices count the whole record: the minute of the gap is 600 samples at 0.1 s
    starts = [w["start"] for w in d["windows"]]
    assert starts == [0, 160, 320, 1100, 1260, 1420]
    assert [w["start_time"] for w in d["windows"]] == pytest.approx([0, 16, 32, 110, 126, 142])
    assert all(not (w["start"] < 1100 < w["end"]) for w in d["windows"])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--rule", "threshold"], "--threshold E"),
        (["--window", "100"], "calibrated on 160-sample windows"),
        (["--threshold", "0.1"], "--threshold applies to --rule threshold"),
        (["--rule-file", "missing.json"], "no such rule file"),
        (["--rule", "classifier"], "no calibrated classifier rule"),
        (["--rule", "classifier", "--threshold", "0.1"], "--threshold applies to --rule threshold"),
    ],
)
def test_detect_usage_errors_are_one_line(files, capsys, extra, message):
    assert main(["detect", files["model"], files["healthy"], *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert err.startswith("valvewatch detect: error:")


def test_detect_without_a_calibrated_rule_or_with_bad_files(files, capsys, tmp_path):
    assert main(["detect", files["bare"], files["healthy"]]) == 2
    assert "no calibrated one-class rule" in capsys.readouterr().err
    assert (
        main(
            [
                "-q",
                "detect",
                files["bare"],
                files["healthy"],
                "--rule",
                "threshold",
                "--threshold",
                "0.01",
            ]
        )
        == 0
    )
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["detect", str(bad), files["healthy"]]) == 2
    assert main(["detect", files["model"], str(tmp_path / "none.csv")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("error:") == 2


def test_detect_help_documents_the_exit_status(capsys):
    assert main(["detect", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--fail-on-fault" in out and "exit status" in out


@pytest.mark.slow
def test_train_calibrates_the_rule_that_detect_uses(files, tmp_path, capsys):
    g = np.random.default_rng(5)
    u = band_limited_uniform(4000, rng=g)
    data = _record(tmp_path / "h.csv", u, simulate(u, noise_std=NOISE, rng=g))
    uv = band_limited_uniform(34000, rng=g)
    val = _record(tmp_path / "v.csv", uv, simulate(uv, noise_std=NOISE, rng=g))
    model = tmp_path / "m.json"
    args = [
        "-q",
        "train",
        data,
        "--validation",
        val,
        "--out",
        str(model),
        "--sigmoids",
        "6",
        "--starts",
        "1",
        "--false-alarm-rate",
        "0.02",
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    # 34000 held-out samples: 212 separate windows, enough for the order statistic
    assert "detector: tolerance rule" in out and "order statistic of 212 held-out" in out
    det = ValveModel.load(str(model)).detector
    assert det["rule"] == "tolerance" and det["false_alarm_rate"] == 0.02
    assert det["method"] == "empirical" and det["threshold"] == det["empirical_threshold"]
    assert det["window"] == 160 and det["calibration_samples"] == 34000
    assert det["calibration_windows"] == 212
    assert main(["-q", "detect", str(model), files["faulty"], "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["threshold"] == pytest.approx(det["threshold"])
    assert [w["faulty"] for w in d["windows"]][5:] == [True] * 5
    # a short held-out part: the threshold comes from the model of the residual
    short = ["-q", "train", data, "--sigmoids", "4", "--starts", "1", "--references", "2"]
    assert main([*short, "--out", str(tmp_path / "s.json")]) == 0
    out = capsys.readouterr().out
    assert "a model of the residual of 1000 held-out samples" in out and "4 reference fits" in out
    det = ValveModel.load(str(tmp_path / "s.json")).detector
    assert det["method"] == "model" and det["references"] == 4
    assert det["threshold"] == pytest.approx(det["model_threshold"])
    # the order statistic of sliding windows, on request, warns about its reliability
    assert main([*short, "--calibration", "conformal", "--out", str(tmp_path / "c.json")]) == 0
    assert "note: the held-out data hold only 6 separate windows" in capsys.readouterr().out
    assert ValveModel.load(str(tmp_path / "c.json")).detector["rule"] == "one-class"


def test_plot_writes_a_png_and_never_overwrites(files, capsys):
    png = files["dir"] / "faulty.png"
    argv = ["-q", "detect", files["model"], files["faulty"], "--start", "20", "--plot", str(png)]
    assert main(argv) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    before = png.read_bytes()
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "already exists" in err and "--force" in err
    assert png.read_bytes() == before
    assert main([*argv, "--force"]) == 0
    assert main(["-q", "detect", files["model"], files["faulty"], "--plot", "x.pdf"]) == 2
    assert "give a name ending in .png" in capsys.readouterr().err
    data = Path(files["faulty"]).read_bytes()
    assert main(["-q", "detect", files["model"], files["faulty"], "--plot", files["faulty"]]) == 2
    assert Path(files["faulty"]).read_bytes() == data  # the input is never a plot target


def test_a_rule_file_of_another_model_or_window_is_refused(files, capsys, tmp_path):
    det = dict(ValveModel.load(files["model"]).detector)
    assert len(det["predictor_signature"]) == 16  # stored by detector_config
    same = tmp_path / "same.json"
    same.write_text(json.dumps(det))
    assert main(["-q", "detect", files["bare"], files["faulty"], "--rule-file", str(same)]) == 0
    capsys.readouterr()
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**det, "predictor_signature": [0.5] * 16}))
    assert main(["detect", files["model"], files["faulty"], "--rule-file", str(other)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"valvewatch detect: error: --rule-file {other}:")
    assert "calibrated for another predictor" in err and "Traceback" not in err
    argv = ["detect", files["model"], files["faulty"], "--rule-file", str(same), "--window", "80"]
    assert main(argv) == 2
    assert "calibrated on 160-sample windows" in capsys.readouterr().err
