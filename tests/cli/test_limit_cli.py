"""``detect --limit KIND=VALUE``: the time until the diagnosed ramp reaches a maintenance
limit, in the table and in ``--json``; no time where no ramp of that kind is diagnosed;
bad limits refused in one line naming the option."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from valvewatch.cli import main
from valvewatch.data import read_dataset
from valvewatch.diagnosis import PhysicalFit
from valvewatch.model import ValveModel
from valvewatch.pipeline import detect_record

FAST = ["--sigmoid-grid", "0,2", "--starts", "1", "--na", "1", "--nb", "1", "--nk", "1",
        "--n-du", "0", "--average", "1", "--references", "2"]  # fmt: skip
SAMPLES, DT = 1600, 0.1
#: Friction from 4 % to 10 % of stroke over the whole record (10 % at its last sample).
RAMP_RATE = 6.0 / (SAMPLES * DT / 3600)  # % of stroke per hour
LIMITS = ["--limit", "friction=20", "--limit", "pressure_offset=-10"]


def _simulate(path: Path, seed: int, *extra: str, samples: int = SAMPLES) -> Path:
    argv = ["simulate", "--out", str(path), "--samples", str(samples), "--seed", str(seed),
            "--noise-std", "0.002", "--friction", "0.04", *extra, "-q"]  # fmt: skip
    assert main(argv) == 0
    return path


def _detect(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[dict, str]:
    """The ``--json`` summary and the table of one record."""
    capsys.readouterr()
    assert main(["detect", *argv, "--json", "-q"]) == 0
    summary: dict = json.loads(capsys.readouterr().out)["summary"]
    assert main(["detect", *argv, "-q"]) == 0
    return summary, capsys.readouterr().out


@pytest.fixture(scope="module")
def valve(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("limit")
    healthy = _simulate(d / "h.csv", 1, samples=3000)
    model = d / "m.json"
    assert main(["train", str(healthy), "--out", str(model), *FAST, "-q"]) == 0
    return {
        "model": model,
        "ramp": _simulate(d / "r.csv", 5, "--fault", f"friction:0.10:0:{SAMPLES}"),
        "constant": _simulate(d / "c.csv", 2, "--fault", "friction:0.08:0"),
        "healthy": _simulate(d / "n.csv", 4),
    }


def test_a_friction_ramp_reaches_the_limit_when_its_true_rate_says(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s, table = _detect(capsys, str(valve["model"]), str(valve["ramp"]), *LIMITS)
    assert s["diagnosis"][0]["fault"] == "friction" and s["diagnosis"][0]["mode"] == "ramp"
    friction, offset = s["time_to_limit"]
    assert set(friction) == {"fault", "limit", "unit", "note", "forecast"}
    assert (friction["fault"], friction["limit"], friction["unit"]) == (
        "friction", 20.0, "% of stroke")  # fmt: skip
    f = friction["forecast"]
    assert set(f) == {"fault", "limit", "unit", "size", "rate", "hours", "interval_h", "reached"}
    assert f["hours"] == pytest.approx((20.0 - 10.0) / RAMP_RATE, rel=0.15)
    assert f["interval_h"][0] <= f["hours"] <= f["interval_h"][1] and f["reached"] is False
    assert friction["note"].startswith("friction reaches 20 % of stroke in about ")
    assert offset["forecast"] is None and offset["unit"] == "kPa"
    assert offset["note"] == (
        "no pressure offset ramp found, so no time to -10 kPa (the diagnosed fault is "
        "friction, not pressure_offset)"
    )
    lines = table.strip().splitlines()
    assert lines[-4].startswith("diagnosis: friction rising, now about ")
    assert lines[-3] == "action: check the packing, lubricate the stem"
    assert lines[-2:] == [f"time to limit: {friction['note']}", f"time to limit: {offset['note']}"]


def test_the_python_api_gives_the_same_through_the_same_names(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    model, rec = ValveModel.load(valve["model"]), read_dataset(valve["ramp"])
    found = detect_record(model, rec, routine=True, limits={"friction": 20.0})  # as detect
    (f,) = found.diagnosis.limits
    assert f.forecast is not None and f.note.startswith("friction reaches 20 % of stroke in ")
    s, _ = _detect(capsys, str(valve["model"]), str(valve["ramp"]), "--limit", "friction=20")
    assert found.summary()["time_to_limit"] == s["time_to_limit"]


def test_a_constant_fault_and_a_healthy_record_give_no_time(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s, table = _detect(capsys, str(valve["model"]), str(valve["constant"]), *LIMITS[:2])
    assert s["diagnosis"][0]["fault"] == "friction" and s["diagnosis"][0]["mode"] == "constant"
    (f,) = s["time_to_limit"]
    assert f["forecast"] is None
    assert f["note"].startswith("no friction ramp found, so no time to 20 % of stroke (the ")
    assert "as a constant size, about 7.99 % of stroke, not a ramp)" in f["note"]
    assert table.strip().splitlines()[-1] == f"time to limit: {f['note']}"
    argv = [str(valve["model"]), str(valve["healthy"]), "--rule", "threshold", "--threshold", "1e9"]
    s, table = _detect(capsys, *argv, *LIMITS[:2])
    assert s["time_to_limit"][0]["forecast"] is None
    assert s["time_to_limit"][0]["note"] == (
        "no friction ramp found, so no time to 20 % of stroke (no diagnosis: no window is faulty)"
    )
    assert " h " not in table.strip().splitlines()[-1]


def test_without_limits_the_summary_has_no_time_to_limit(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [str(valve["model"]), str(valve["healthy"]), "--rule", "threshold", "--threshold", "1e9"]
    s, table = _detect(capsys, *argv)
    assert "time_to_limit" not in s and "time to limit" not in table


@pytest.mark.parametrize(
    ("limit", "words"),
    [
        ("frction=20", "--limit must be KIND=VALUE with KIND one of friction, pressure_offset"),
        ("frction=20", "sensor_gain. Got frction=20 instead."),
        ("friction=nan", "--limit must be KIND=VALUE with a finite number as VALUE. Got fric"),
        ("friction=inf", "--limit must be KIND=VALUE with a finite number as VALUE"),
        ("pressure_offset=0", "healthy valve's pressure offset (0). Got pressure_offset=0 inst"),
        ("friction", "argument --limit: expected KIND=VALUE"),
        ("friction=", "argument --limit: expected KIND=VALUE"),
        ("=20", "argument --limit: expected KIND=VALUE"),
        ("friction=20%", "argument --limit: expected KIND=VALUE"),
    ],
)
def test_a_bad_limit_is_one_line_naming_the_option(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str], limit: str, words: str
) -> None:
    capsys.readouterr()
    argv = ["detect", str(valve["model"]), str(valve["ramp"]), f"--limit={limit}"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and "Traceback" not in err


def test_a_limit_at_the_healthy_friction_is_refused(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    fit = PhysicalFit.from_dict(json.loads(valve["model"].read_text())["physical"])
    capsys.readouterr()
    argv = [
        "detect",
        str(valve["model"]),
        str(valve["ramp"]),
        f"--limit=friction={100 * fit.friction!r}",
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--limit must be a limit other than the healthy valve's friction" in err


def test_a_residual_bank_refuses_limits(
    valve: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    bank = Path(__file__).parents[1] / "model" / "data" / "bank_v1.json"
    capsys.readouterr()
    assert main(["detect", str(bank), str(valve["ramp"]), "--limit", "friction=20"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("valvewatch detect: error: --limit: ")
    assert "is a residual bank, which gives no diagnosis" in err
