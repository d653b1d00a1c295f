"""train --residual: a bank of residual predictors learned from a DAMADICS file, written
as a bank file, read back with every check, used by detect (each residual's energy,
which fired) and shown by model-info."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from valvewatch.cli import main
from valvewatch.evaluation.damadics._record import dgen_record
from valvewatch.model import load_bank
from valvewatch.valve.damadics import ActuatorFault

FAST = ["--time-col", "t_s", "--na", "2", "--nb", "2", "--nk", "1", "--n-du", "0",
        "--sigmoids", "2", "--starts", "1", "--average", "1", "--references", "0",
        "-q"]  # fmt: skip
BANK = ["--residual", "X=CV", "--residual", "F=X,P1,P2"]


def _write(path: Path, n: int, seed: int, fault: ActuatorFault | None = None) -> Path:
    """A simulated DAMADICS A3 record (DGen's signals, 1 s) with the measured columns."""
    r = dgen_record(n, fault=fault, rng=seed)
    cols = np.column_stack([r.time_s, r.cv, r.x, r.flow, r.p1, r.p2])
    np.savetxt(path, cols, delimiter=",", header="t_s,CV,X,F,P1,P2", comments="", fmt="%.7g")
    return path


@pytest.fixture(scope="module")
def bank(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("bank")
    train = _write(d / "healthy.csv", 3000, 1)
    out = d / "bank.json"
    assert main(["train", str(train), "--out", str(out), *FAST, *BANK]) == 0
    return {"dir": d, "train": train, "bank": out}


def _detect_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:
    capsys.readouterr()
    assert main(["detect", *argv, "--json", "-q"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_round_trip_keeps_every_member(bank: dict[str, Path]) -> None:
    b = load_bank(bank["bank"])
    assert b.names == ("X", "F")
    assert [m.inputs for m in b.members] == [("CV",), ("X", "P1", "P2")]
    assert b.false_alarm_rate == 0.01 and b.rate_each == 0.005
    doc = json.loads(bank["bank"].read_text())
    assert doc["format"] == "valvewatch-bank" and doc["format_version"] == 1
    again_doc = json.loads(json.dumps(b.to_dict()))
    for m, n in zip(again_doc["members"], doc["members"], strict=True):  # floats by repr
        for key in ("orders", "scaling", "weights", "members", "detector", "data"):
            assert m["model"][key] == n["model"][key], (m["name"], key)
    again = bank["dir"] / "again.json"
    b.save(again)
    c = load_bank(again)
    u = np.linspace(0.2, 0.8, 50)
    e = np.column_stack([np.full(50, 0.5), np.full(50, 0.6)])
    for m, n in zip(b.members, c.members, strict=True):
        extra = e if m.name == "F" else None
        y0 = np.full(2, 0.5)
        np.testing.assert_array_equal(
            m.model.network.predict(u, y_init=y0, extra=extra),
            n.model.network.predict(u, y_init=y0, extra=extra),
        )


def test_model_info_shows_the_bank(bank: dict[str, Path], capsys) -> None:
    assert main(["model-info", str(bank["bank"])]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"residual bank {bank['bank']}: 2 residuals (X, F)")
    assert "residual F from X, P1, P2:" in out and "0.5 % false alarms" in out
    assert main(["model-info", str(bank["bank"]), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert [m["name"] for m in facts["members"]] == ["X", "F"]


def test_a_flow_fault_fires_f_and_not_x(bank: dict[str, Path], capsys) -> None:
    # f18 (bypass open) and f19 (flow sensor) change F' and leave the stem alone
    for kind, direction in (("f18", 1.0), ("f19", -1.0)):
        fault = ActuatorFault(kind, 0.25, start_s=800.0, direction=direction)
        rec = _write(bank["dir"] / f"{kind}.csv", 1440, 7, fault)
        out = _detect_json(capsys, [str(bank["bank"]), str(rec)])
        s = out["summary"]
        assert s["bank"] is True and s["residuals_fired"] == ["F"], kind
        early = [w for w in out["windows"] if w["end"] <= 800]
        late = [w for w in out["windows"] if w["start"] >= 800 + 0]
        assert early and not any(w["faulty"] for w in early)
        assert late and all(w["fired"] == ["F"] for w in late)
        assert set(out["windows"][0]["energy_residual"]) == {"X", "F"}


def test_overall_false_alarm_rate_on_fresh_healthy_data(bank: dict[str, Path], capsys) -> None:
    fresh = _write(bank["dir"] / "fresh.csv", 8000, 11)
    out = _detect_json(capsys, [str(bank["bank"]), str(fresh)])
    n, k = out["summary"]["windows"], out["summary"]["faulty"]
    assert n == 50
    # at most 1 % of windows; P(more than 3 of 50 | p = 0.01) = 0.0016
    assert k <= 3


def test_the_table_names_the_fired_residuals(bank: dict[str, Path], capsys) -> None:
    rec = bank["dir"] / "f18.csv"
    if not rec.exists():
        _write(rec, 1440, 7, ActuatorFault("f18", 0.25, start_s=800.0))
    capsys.readouterr()
    assert main(["detect", str(bank["bank"]), str(rec), "-q"]) == 0
    out = capsys.readouterr().out
    assert "E_r X" in out and "E_r F" in out
    assert "residuals: X fired in 0 of 9; F fired in" in out
    assert out.splitlines()[-2].startswith("summary: ")


def _tampered(bank: dict[str, Path], name: str, change) -> Path:
    doc = json.loads(bank["bank"].read_text())
    change(doc)
    p = bank["dir"] / name
    p.write_text(json.dumps(doc))
    return p


def _set(path: list, value):
    def change(doc):
        d = doc
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value

    return change


@pytest.mark.parametrize(
    ("name", "change", "says"),
    [
        ("version.json", _set(["format_version"], 2), "field 'format_version' is 2"),
        ("rate.json", _set(["false_alarm_rate"], 0.02), "the bank's share for 2 members"),
        ("window.json", _set(["window"], 100), "the bank's window is 100"),
        ("name.json", _set(["members", 1, "name"], "Q"), "predicts column 'F', not 'Q'"),
        ("twice.json", _set(["members", 1, "name"], "X"), "appears twice"),
        (
            "shape.json",
            _set(["members", 1, "model", "weights", "linear"], [0.0, 1.0]),
            "members[1] ('F')",
        ),
        ("empty.json", _set(["members"], []), "1..16 members"),
        ("comb.json", _set(["combination"], "max"), "field 'combination'"),
    ],
)
def test_a_tampered_bank_is_one_line_exit_2(bank, capsys, name, change, says) -> None:
    p = _tampered(bank, name, change)
    capsys.readouterr()
    assert main(["detect", str(p), str(bank["train"]), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err and says in err, err
    assert main(["model-info", str(p)]) == 2
    assert says in capsys.readouterr().err


def test_a_damaged_bank_file_is_one_line(bank, capsys) -> None:
    p = bank["dir"] / "cut.json"
    p.write_text(bank["bank"].read_text()[:5000])
    assert main(["detect", str(p), str(bank["train"]), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a valvewatch bank file (invalid JSON" in err


@pytest.mark.parametrize(
    ("extra", "says"),
    [
        (["--residual", "X"], "expected OUT=IN[,EXTRA...]"),
        (["--residual", "X=X"], "cannot drive itself"),
        (["--residual", "X=CV", "--input-col", "CV"], "--input-col cannot be given with it"),
        (["--residual", "X=CV", "--residual", "X=P1"], "'X' is predicted twice"),
        (["--residual", "X=CV", "--column-range", "P9=0,1"], "'P9' is in no --residual"),
        (["--column-range", "X=0,1"], "--column-range is given without --residual"),
        (["--residual", "X=CV,P7"], "P7"),
    ],
)
def test_bank_options_errors_are_one_line(bank, capsys, extra, says) -> None:
    out = bank["dir"] / "never.json"
    assert main(["train", str(bank["train"]), "--out", str(out), *FAST, *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_detect_refuses_model_options_with_a_bank(bank, capsys) -> None:
    assert main(["detect", str(bank["bank"]), str(bank["train"]), "--rule", "one-class"]) == 2
    assert "is a residual bank" in capsys.readouterr().err
    assert main(["detect", str(bank["bank"]), str(bank["train"]), "--window", "50"]) == 2
    assert "use --window 160" in capsys.readouterr().err
