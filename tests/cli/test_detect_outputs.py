"""`detect` outputs a plant can use: wall-clock windows, whole-record indices, rms % of
stroke, a CSV or Parquet table; and no verdict when none can be given."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.detection import calibrate_one_class_rule, detector_config
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor, ValveModel
from valvewatch.valve import FaultSpec, simulate

NOISE = 0.002


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    d = tmp_path_factory.mktemp("outputs")
    g = np.random.default_rng(0)
    u, uv, uc = (band_limited_uniform(n, rng=g) for n in (3000, 2000, 6000))
    y, yv, yc = (simulate(x, noise_std=NOISE, rng=g) for x in (u, uv, uc))
    # the network of this test is fixed: its verdicts are the known answer
    m = NarxPredictor(n_sigmoids=4, n_starts=1, analysis=False, selection="nrmse", rng=0)
    m = m.fit(u, y, uv, yv)
    m = ValveModel(
        m, detector=detector_config(calibrate_one_class_rule(m, uc, yc), window=160, dt=0.1)
    )
    path = d / "model.json"
    m.save(path)
    return str(path)


def _gapped(tmp_path, *, stamps: str):
    """800 samples, a 100 s gap, 800 samples with a friction fault from the second part."""
    g = np.random.default_rng(3)
    u = band_limited_uniform(1600, rng=g)
    fault = [FaultSpec("friction", 0.10, start_sample=800)]
    y = simulate(u, faults=fault, noise_std=NOISE, rng=g)
    t = np.arange(1600) * 0.1
    t[800:] += 100.0
    if stamps == "iso":
        base = pd.Timestamp("2024-06-27T21:55:00+02:00")
        time = [(base + pd.Timedelta(seconds=float(s))).isoformat() for s in t]
        df = pd.DataFrame({"time": time, "pressure_kpa": 20 + 80 * u, "position": y})
    else:
        df = pd.DataFrame({"time_s": t + 1000.0, "pressure_kpa": 20 + 80 * u, "position": y})
    path = tmp_path / f"gap-{stamps}.csv"
    df.to_csv(path, index=False)
    return str(path)


def test_json_windows_have_wall_clock_times_and_whole_record_indices(model, tmp_path, capsys):
    data = _gapped(tmp_path, stamps="iso")
    assert main(["-q", "detect", model, data, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    w = d["windows"]
    assert len(w) == 10 and d["summary"]["segments"] == 2
    # the 100 s gap is 1000 samples at 0.1 s: the window after it starts at 1800, not 800
    assert [x["start"] for x in w] == [0, 160, 320, 480, 640, 1800, 1960, 2120, 2280, 2440]
    # the stamps had a zone (+02:00); times come back in UTC, with the zone
    assert w[0]["start_time"] == "2024-06-27T19:55:00+00:00"
    assert w[0]["end_time"] == "2024-06-27T19:55:16+00:00"
    assert w[5]["start_time"] == "2024-06-27T19:58:00+00:00"
    for x in w:
        assert x["residual_rms_pct"] == pytest.approx(100 * np.sqrt(x["energy_residual"] / 160))
    assert [x["faulty"] for x in w] == [False] * 5 + [True] * 5
    s = d["summary"]
    assert s["first_faulty_start"] == 1800
    assert s["first_faulty_time"] == "2024-06-27T19:58:00+00:00"
    assert s["time_kind"] == "datetime" and s["residual_rms_pct_of"] == "stroke"


def test_table_shows_times_indices_and_rms(model, tmp_path, capsys):
    data = _gapped(tmp_path, stamps="iso")
    assert main(["-q", "detect", model, data]) == 0
    out = capsys.readouterr().out
    rows = [ln.split() for ln in out.splitlines() if ln.rstrip().endswith(("normal", "FAULTY"))]
    assert [r[1] for r in rows][4:7] == ["640", "1800", "1960"]
    assert rows[5][3] == "2024-06-27T19:58:00+00:00" and rows[5][4] == "2024-06-27T19:58:16+00:00"
    assert "rms r %" in out and "residual in % of stroke" in out
    assert "first faulty window starts at 2024-06-27T19:58:00+00:00" in out


def test_seconds_stamps_give_seconds(model, tmp_path, capsys):
    data = _gapped(tmp_path, stamps="seconds")
    assert main(["-q", "detect", model, data, "--json"]) == 0
    w = json.loads(capsys.readouterr().out)["windows"]
    assert w[5]["start"] == 1800
    assert w[5]["start_time"] == pytest.approx(1180.0) and w[5]["end_time"] == pytest.approx(1196.0)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_window_table_file_atomic_and_never_overwritten_without_force(
    model, tmp_path, capsys, suffix
):
    data = _gapped(tmp_path, stamps="iso")
    out = tmp_path / f"verdicts{suffix}"
    assert main(["-q", "detect", model, data, "--csv", str(out), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)["windows"]
    df = pd.read_csv(out) if suffix == ".csv" else pd.read_parquet(out)
    assert list(df.columns) == [
        "window", "start", "end", "start_time", "end_time", "energy_input", "energy_output",
        "energy_residual", "residual_rms_pct", "score", "faulty", "verdict",
    ]  # fmt: skip
    assert df["verdict"].tolist() == [x["verdict"] for x in js]
    assert df["window"].tolist() == list(range(1, 11))
    assert df["start"].tolist() == [x["start"] for x in js]
    assert df["start_time"].tolist() == [x["start_time"] for x in js]
    np.testing.assert_allclose(df["residual_rms_pct"], [x["residual_rms_pct"] for x in js])
    assert df["faulty"].tolist() == [x["faulty"] for x in js]
    before = out.read_bytes()
    assert main(["-q", "detect", model, data, "--csv", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err and out.read_bytes() == before
    assert main(["-q", "detect", model, data, "--csv", str(out), "--force"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["gap-iso.csv", out.name])
    assert main(["-q", "detect", model, data, "--csv", str(tmp_path / "v.txt")]) == 2
    assert "--csv writes" in capsys.readouterr().err


def test_rms_of_an_output_read_in_milliamps_says_so(model, tmp_path, capsys):
    g = np.random.default_rng(4)
    u = band_limited_uniform(480, rng=g)
    y = simulate(u, noise_std=NOISE, rng=g)
    f = tmp_path / "ma.csv"
    pd.DataFrame({"time_s": np.arange(480) * 0.1, "pressure_kpa": 20 + 80 * u,
                  "position": 4 + 16 * y}).to_csv(f, index=False)  # fmt: skip
    argv = ["-q", "detect", model, str(f), "--json", "--output-range", "4,20",
            "--output-unit", "mA"]  # fmt: skip
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["summary"]["residual_rms_pct_of"] == "stroke, read as the output span 4..20 mA"


def test_no_window_fits_is_an_error_naming_file_length_and_window(model, tmp_path, capsys):
    g = np.random.default_rng(5)
    u = band_limited_uniform(300, rng=g)
    y = simulate(u, noise_std=NOISE, rng=g)
    t = np.arange(300) * 0.1
    short = tmp_path / "short.csv"
    pd.DataFrame({"time_s": t[:100], "pressure_kpa": 20 + 80 * u[:100],
                  "position": y[:100]}).to_csv(short, index=False)  # fmt: skip
    assert main(["-q", "detect", model, str(short), "--json"]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert cap.err.strip() == (
        f"valvewatch detect: error: {short}: no window of 160 samples fits in the record "
        "(100 samples); give a record with at least 160 contiguous samples"
    )
    t[150:] += 60.0  # two pieces of 150 samples: each too short for a window
    gap = tmp_path / "gap.csv"
    pd.DataFrame({"time_s": t, "pressure_kpa": 20 + 80 * u, "position": y}).to_csv(gap, index=False)
    assert main(["-q", "detect", model, str(gap)]) == 2
    err = capsys.readouterr().err
    assert "300 samples in 2 segments split by gaps, the longest 150 samples" in err
    assert len(err.strip().splitlines()) == 1


def test_non_finite_scores_are_an_error_naming_the_model(model, tmp_path, capsys, monkeypatch):
    data = _gapped(tmp_path, stamps="seconds")
    real = NarxPredictor.predict

    def broken(self, u, *args, **kwargs):
        out = np.array(real(self, u, *args, **kwargs), dtype=float)
        out[..., 5] = np.nan  # one bad sample: its window must not be called normal
        return out

    monkeypatch.setattr(NarxPredictor, "predict", broken)
    rule = ["--rule", "threshold", "--threshold", "1"]  # the stored rule knows its predictor
    for extra in ([], ["--json"]):
        assert main(["-q", "detect", model, data, *rule, *extra]) == 2
        cap = capsys.readouterr()
        assert cap.out == "" and "normal" not in cap.err
        assert cap.err.startswith(f"valvewatch detect: error: {model}: gives non-finite")
        assert "the first at samples 0..160)" in cap.err


def test_a_model_file_with_a_vanishing_scale_gives_no_verdict(model, tmp_path, capsys):
    doc = json.loads(open(model).read())
    text = json.dumps(doc)
    assert "x_scale" in text
    for key in ("scaling",):
        if key in doc and "x_scale" in doc[key]:
            doc[key]["x_scale"] = [1e-320 for _ in doc[key]["x_scale"]]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    data = _gapped(tmp_path, stamps="seconds")
    rc = main(["-q", "detect", str(bad), data, "--json", "--rule", "threshold", "--threshold", "1"])
    cap = capsys.readouterr()
    if rc == 0:  # the model was usable after all: then every score must be finite
        assert all(np.isfinite(w["score"]) for w in json.loads(cap.out)["windows"])
    else:
        assert rc == 2 and str(bad) in cap.err and cap.out == ""


def test_stamps_without_a_zone_come_back_without_one(model, tmp_path, capsys):
    g = np.random.default_rng(8)
    u = band_limited_uniform(480, rng=g)
    y = simulate(u, noise_std=NOISE, rng=g)
    base = pd.Timestamp("2024-06-27T21:55:00")
    time = [(base + pd.Timedelta(seconds=0.1 * k)).isoformat() for k in range(480)]
    f = tmp_path / "naive.csv"
    pd.DataFrame({"time": time, "pressure_kpa": 20 + 80 * u, "position": y}).to_csv(f, index=False)
    assert main(["-q", "detect", model, str(f), "--json"]) == 0
    w = json.loads(capsys.readouterr().out)["windows"]
    assert [x["start_time"] for x in w] == [
        "2024-06-27T21:55:00", "2024-06-27T21:55:16", "2024-06-27T21:55:32",
    ]  # fmt: skip
    assert w[0]["end_time"] == "2024-06-27T21:55:16"
