"""train stores the healthy physical fit; detect diagnoses the faulty windows with it;
model-info shows it; old models say that the diagnosis is unavailable."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from valvewatch.cli import main
from valvewatch.diagnosis import PhysicalFit
from valvewatch.pipeline import MAX_WINDOWS

DATA = Path(__file__).parents[1] / "model" / "data"
FAST = ["--sigmoid-grid", "0,2", "--starts", "1", "--na", "1", "--nb", "1", "--nk", "1",
        "--n-du", "0", "--average", "1", "--references", "2"]  # fmt: skip


def _simulate(path: Path, seed: int, *extra: str, samples: int = 1600) -> Path:
    argv = ["simulate", "--out", str(path), "--samples", str(samples), "--seed", str(seed),
            "--noise-std", "0.002", *extra]  # fmt: skip
    assert main(argv) == 0
    return path


@pytest.fixture(scope="module")
def valve(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("diag")
    healthy = _simulate(d / "h.csv", 1, "--friction", "0.04", samples=3000)
    model = d / "m.json"
    assert main(["train", str(healthy), "--out", str(model), *FAST, "-q"]) == 0
    return {
        "dir": d,
        "model": model,
        "friction": _simulate(d / "f.csv", 2, "--friction", "0.08"),
        "offset": _simulate(d / "o.csv", 3, "--friction", "0.04", "--pressure-offset-kpa", "-5"),
        "healthy": _simulate(d / "n.csv", 4, "--friction", "0.04"),
    }


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(["detect", *argv, "--json", "-q"]) == 0
    out: dict = json.loads(capsys.readouterr().out)
    return out


def test_train_stores_and_prints_the_physical_fit(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    fit = PhysicalFit.from_dict(json.loads(valve["model"].read_text())["physical"])
    assert abs(fit.friction - 0.04) < 0.003 and abs(fit.stroke_time_s - 2.0) < 0.1
    assert main(["model-info", str(valve["model"])]) == 0
    text = capsys.readouterr().out
    assert f"healthy valve (physical model): friction {100 * fit.friction:.2f} % of stroke" in text
    assert main(["model-info", str(valve["model"]), "--json"]) == 0
    assert PhysicalFit.from_dict(json.loads(capsys.readouterr().out)["physical"]) == fit


def test_detect_names_a_friction_rise_and_sizes_it(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = _json(capsys, str(valve["model"]), str(valve["friction"]))["summary"]
    top = s["diagnosis"][0]
    assert top["fault"] == "friction" and top["unit"] == "% of stroke"
    assert abs(top["size"] - 8.0) < 0.3 and top["interval"][0] <= top["size"] <= top["interval"][1]
    assert abs(top["baseline"] - 4.0) < 0.3
    assert [h["probability"] for h in s["diagnosis"]] == sorted(
        (h["probability"] for h in s["diagnosis"]), reverse=True
    )
    assert s["diagnosis_detail"]["unknown"] is False
    assert s["diagnosis_condition"] == "friction rose from 4.0 % to about 8 % of stroke"
    assert s["diagnosis_action"] == "check the packing, lubricate the stem"
    assert main(["detect", str(valve["model"]), str(valve["friction"]), "-q"]) == 0
    diag, action = capsys.readouterr().out.strip().splitlines()[-2:]
    assert diag.startswith("diagnosis: friction rose from 4.0 % to about 8.0 % of stroke")
    assert action == "action: check the packing, lubricate the stem"


def test_an_offset_present_throughout_is_named_with_its_twin(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = _json(capsys, str(valve["model"]), str(valve["offset"]))["summary"]
    group = s["diagnosis_detail"]["group"]
    assert "pressure_offset" in group and "sensor_bias" in group  # the same model here
    off = next(h for h in s["diagnosis"] if h["fault"] == "pressure_offset")
    assert abs(off["size"] - -5.0) < 0.3 and off["unit"] == "kPa"
    assert "the record cannot tell this from" in s["diagnosis_note"]


def test_no_faulty_window_no_diagnosis(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [str(valve["model"]), str(valve["healthy"]), "--rule", "threshold", "--threshold", "1e9"]
    s = _json(capsys, *argv)["summary"]
    assert s["diagnosis"] is None and s["diagnosis_note"] == "no diagnosis: no window is faulty"
    assert s["diagnosis_condition"] is None and s["diagnosis_action"] is None


def test_an_old_model_says_diagnosis_unavailable(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    old = DATA / "model_v1_with_notes.json"
    argv = [str(old), str(valve["friction"]), "--rule", "threshold", "--threshold", "1e-12"]
    s = _json(capsys, *argv)["summary"]
    assert s["faulty"] == s["windows"] > 0
    assert s["diagnosis"] is None
    assert s["diagnosis_note"].startswith("diagnosis unavailable: the model stores no healthy")
    assert main(["model-info", str(old)]) == 0
    assert "healthy valve (physical model): not stored" in capsys.readouterr().out


def test_plot_draws_the_fitted_faulty_model(valve: dict[str, Path]) -> None:
    png = valve["dir"] / "f.png"
    argv = ["detect", str(valve["model"]), str(valve["friction"]), "--plot", str(png), "-q"]
    assert main(argv) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_reproduce_diagnosis_prints_the_tables_and_json(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "d.json"
    argv = ["reproduce", "diagnosis", "--trials", "1", "--segment", "320", "--seed", "3", "-q"]
    assert main([*argv, "--json", "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d == json.loads(out.read_text())
    assert d["protocol"] == "onset" and d["settings"]["seed"] == 3
    assert set(d["valves"]) == {"paper", "fast", "slow-sticky", "noisy", "low-friction"}
    c = d["confusion"]
    assert sum(map(sum, c["counts"])) == 5 * 11  # every trial counted once
    assert c["rows"][0] == "friction" and c["rows"][-1] == "healthy"
    kinds = {r["kind"]: r for r in d["kinds"]}
    assert kinds["friction"]["trials"] == 10 and kinds["pressure_offset"]["trials"] == 20
    assert kinds["pressure_offset"]["unit"] == "kPa"
    assert kinds["friction"]["error_p90"] < 1.0  # % of stroke: far inside the target
    assert main(argv) == 0
    text = capsys.readouterr().out
    for part in ("per valve", "paper valve, per case:", "friction 5 -> 10 %", "confusion"):
        assert part in text
    assert main([*argv, "--protocol", "sometimes"]) == 2
    assert "--protocol" in capsys.readouterr().err
    assert main([*argv, "--out", str(out)]) == 2  # exists, no --force


def test_detect_names_a_ramping_fault_with_its_rate(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """Friction ramping 4 -> 10 % over the whole record: 'rising, now about ...'."""
    rec = _simulate(
        valve["dir"] / "r.csv", 5, "--friction", "0.04", "--fault", "friction:0.10:0:1600"
    )
    capsys.readouterr()  # what simulate printed
    s = _json(capsys, str(valve["model"]), str(rec))["summary"]
    top = s["diagnosis"][0]
    assert top["fault"] == "friction" and top["mode"] == "ramp"
    assert top["rate_unit"] == "% of stroke/h" and top["rate"] > 0
    assert top["size"] > 8.0  # the size now, near the record's end (10 % at its last sample)
    assert s["diagnosis_detail"]["unknown"] is False
    assert s["diagnosis_note"].startswith("friction rising, now about ")
    assert main(["detect", str(valve["model"]), str(rec), "-q"]) == 0
    assert "diagnosis: friction rising, now about" in capsys.readouterr().out


def test_a_fault_that_grew_and_stayed_is_sized_now_with_its_growth_and_onset(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """An offset ramping 0 -> -6 kPa over samples 2000..8000 (36 kPa/h), then steady to
    the end: more flagged windows than one diagnosis takes, so the first and the last are
    diagnosed apart. The first ones alone said about half the size (the ramp's first part)."""
    rec = _simulate(
        valve["dir"] / "grew.csv", 5, "--friction", "0.04", "--fault",
        "pressure_offset:-6:2000:6000", samples=16000,
    )  # fmt: skip
    capsys.readouterr()
    s = _json(capsys, str(valve["model"]), str(rec))["summary"]
    top = s["diagnosis"][0]
    assert top["fault"] == "pressure_offset" and top["mode"] == "constant"
    assert abs(top["size"] - (-6.0)) < 0.3  # the size now, not the ramp's early size
    assert 2000 <= top["onset"] <= 3000  # fitted from the data, never before the fault
    assert s["diagnosis_detail"]["windows"] == 2 * MAX_WINDOWS
    m = re.search(r"it grew at about ([-+0-9.]+) kPa/h", s["diagnosis_note"])
    assert m and abs(float(m.group(1)) - (-36.0)) < 5.0, s["diagnosis_note"]
    assert "and the last 25 faulty windows" in s["diagnosis_note"]


@pytest.mark.slow
def test_reproduce_diagnosis_ramp_protocol(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["reproduce", "diagnosis", "--protocol", "ramp", "--trials", "1", "--segment", "320"]
    assert main([*argv, "--seed", "3", "-q", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["protocol"] == "ramp" and d["settings"]["ramp"] is True
    assert sum(map(sum, d["confusion"]["counts"])) == 5 * 5
    rows = d["valves"]["paper"]["table"]
    assert rows[0]["case"] == "friction 5 -> 10 % ramp"
    assert all(r["rate_error"]["median"] is not None for r in rows)
    assert main([*argv, "--seed", "3", "-q"]) == 0
    text = capsys.readouterr().out
    assert "Ramping-fault trials" in text and "rate error median" in text
