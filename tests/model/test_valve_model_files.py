"""A ValveModel loads every model file format version and the bank file bit for bit.

``data/model_v3_rule_physical.json`` (format 3: ``valvewatch train`` with a calibrated
tolerance rule, a data mapping and the healthy valve's physical fit),
``data/model_v4_extra.json`` (format 4: a supply pressure as an extra measured input)
and ``data/bank_v1.json`` (bank format 1: residuals X from CV and F from X, P1, P2)
were written by ``valvewatch train`` of the release before :class:`ValveModel`, when
the rule, the mapping and the fit hung on the predictor. ``data/detections.json``
holds what that release's ``detect --json`` printed for each of them on
``data/sticky_v3.csv`` (a 10 % friction record), ``data/plant_v4.csv`` and
``data/damadics_bank.csv``, and the library's window scores of every older file
(versions 1, 2 and 3 of ``test_saved_files.py``) on one fixed record.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from valvewatch.cli import main
from valvewatch.detection import detect, rule_class
from valvewatch.model import ValveModel, load_model

DATA = Path(__file__).parent / "data"
EXPECTED = json.loads((DATA / "detections.json").read_text(encoding="utf-8"))
VERSIONS = {
    "model_v1_single.json": 1,
    "model_v2_ensemble.json": 2,
    "model_v1_with_notes.json": 1,
    "model_v3_mapped.json": 3,
    "model_v3_rule_physical.json": 3,
    "model_v4_extra.json": 4,
}
#: The sections a file is read for; ``estimator`` and ``training`` gain the fields of
#: today's release when an older file is written again, as ``NarxPredictor.save`` did.
SECTIONS = ("format", "format_version", "orders", "scaling", "n_sigmoids", "weights",
            "members", "analysis", "cv_curve", "detector", "data", "physical")  # fmt: skip


@pytest.mark.parametrize("name", sorted(VERSIONS))
def test_each_format_version_loads_and_writes_the_same_document(name: str, tmp_path) -> None:
    v = ValveModel.load(DATA / name)
    assert v.file_info["format_version"] == VERSIONS[name] and not v.is_bank
    doc = json.loads((DATA / name).read_text(encoding="utf-8"))
    again = json.loads(v.save(tmp_path / name).read_text(encoding="utf-8"))
    for key in SECTIONS:  # what the prediction, the rule and the diagnosis read
        assert again.get(key) == doc.get(key), key


@pytest.mark.parametrize("name", [k for k in sorted(VERSIONS) if k != "model_v4_extra.json"])
def test_scores_and_verdicts_are_those_of_the_release_that_wrote_the_file(name: str) -> None:
    v = ValveModel.load(DATA / name)
    rec = EXPECTED["lib_input"]
    u, y = np.array(rec["u"]), np.array(rec["y"])
    if v.has_rule:
        rule, window, restart = v.rule()
    else:
        rule, window, restart = rule_class("threshold").from_threshold(0.05), 160, "segment"
    res = detect(v.network, u, y, rule, window=window, restart=restart)
    want = EXPECTED[f"lib_{name}"]
    assert res.score.tolist() == want["score"]  # bit for bit
    assert res.energies.residual.tolist() == want["energy_residual"]
    assert res.faulty.astype(bool).tolist() == want["faulty"]


def _detect_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    capsys.readouterr()
    assert main(["detect", *argv, "--json", "-q"]) == 0
    out = json.loads(capsys.readouterr().out)
    for k in ("model", "data"):
        out["summary"].pop(k)
    return out


@pytest.mark.parametrize(
    ("key", "argv"),
    [
        ("cli_v3", ["model_v3_rule_physical.json", "sticky_v3.csv"]),
        ("cli_v4", ["model_v4_extra.json", "plant_v4.csv", "--time-col", "t_s",
                    "--input-col", "CV_pct", "--output-col", "X_pct"]),
        ("cli_bank", ["bank_v1.json", "damadics_bank.csv", "--time-col", "t_s"]),
    ],
)  # fmt: skip
def test_detect_gives_the_verdicts_of_the_release_that_wrote_the_file(
    key: str, argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    files = [str(DATA / a) for a in argv[:2]]
    got = _detect_json(capsys, [*files, *argv[2:]])
    want = EXPECTED[key]
    for w in got["windows"]:  # the verdict word is new; everything else is as it was
        assert w.pop("verdict") == ("faulty" if w["faulty"] else "normal")
    assert got["windows"] == want["windows"]
    # the diagnosis's ramp fits are least-squares solves whose last digits follow the
    # machine's LAPACK kernels; everything else in the summary is exact
    # the condition and the recommended action are new keys; they follow the diagnosis
    action = got["summary"].pop("diagnosis_action", None)
    condition = got["summary"].pop("diagnosis_condition", None)
    assert (action is None) == (condition is None) == (got["summary"].get("diagnosis") is None)
    got_diagnosis = got["summary"].pop("diagnosis", None)
    want_diagnosis = want["summary"].pop("diagnosis", None)
    assert got["summary"] == want["summary"]
    assert _close(got_diagnosis, want_diagnosis)


def _close(a: Any, b: Any) -> bool:
    """Equal, floats to 1e-9 relative (lists and dicts item by item)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-9, abs=1e-12)
    return bool(a == b)


def test_the_bank_file_keeps_its_members_as_valve_models(tmp_path) -> None:
    v = ValveModel.load(DATA / "bank_v1.json")
    assert v.is_bank and [m.name for m in v.members] == ["X", "F"] and v.window == 160
    assert all(isinstance(m.model, ValveModel) and m.model.has_rule for m in v.members)
    doc = json.loads((DATA / "bank_v1.json").read_text(encoding="utf-8"))
    again = json.loads(v.save(tmp_path / "b.json").read_text(encoding="utf-8"))
    for key in ("format", "format_version", "false_alarm_rate", "combination", "window", "notes"):
        assert again[key] == doc[key], key
    for m, n in zip(again["members"], doc["members"], strict=True):
        assert m["name"] == n["name"]
        for key in SECTIONS:
            assert m["model"].get(key) == n["model"].get(key), (m["name"], key)


def test_the_predictor_alone_carries_no_section_of_the_file() -> None:
    p = load_model(DATA / "model_v3_rule_physical.json")
    v = ValveModel.load(DATA / "model_v3_rule_physical.json")
    assert v.detector is not None and v.data_mapping is not None and v.physical_fit is not None
    for name in ("detector_", "data_mapping_", "physical_fit_"):
        assert not hasattr(p, name)
    assert ValveModel(p).detector is None
    with pytest.raises(TypeError):
        ValveModel(None)
