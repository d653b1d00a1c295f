"""``train`` stores the model file's ``routine`` section: the routine-data judgement made
from the healthy physical fit on the training record, and what that record can show.

Older model files have no section and load as before (``routine`` None).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from valvewatch._errors import ModelFileError
from valvewatch.model import ValveModel
from valvewatch.pipeline import TrainingSettings, routine_detector

OLD = Path(__file__).parents[1] / "model" / "data"


def test_train_stores_the_section_and_reports_what_the_record_can_show(trained) -> None:
    sec = trained.model.routine
    assert sec is not None and sec["kind"] == "routine" and sec["version"] == 1
    det = routine_detector(sec)
    assert det.window == TrainingSettings().window
    assert det.false_alarm_rate == TrainingSettings().false_alarm_rate
    assert det.fit.to_dict() == dict(trained.model.physical_fit)  # the stored fit, not a refit
    rep = trained.routine_report
    assert rep is not None and rep.sufficient
    assert sec["report"] == rep.to_dict()
    assert set(rep.can_show) == {"friction", "pressure_offset", "stroke_time", "time_constant"}
    assert rep.can_show["friction"] > 0.5  # setpoint steps every few minutes: reversals
    assert rep.can_show["stroke_time"] < 0.5  # a closed loop rarely drives it at full speed
    assert rep.reversals >= 10 and 0.0 < rep.standstill < 1.0
    assert "reversals" in rep.describe() and "stroke_time" in rep.describe()
    assert trained.routine_note.startswith("routine-data judgement stored")


def test_the_section_survives_the_model_file(trained, tmp_path: Path) -> None:
    path = tmp_path / "m.json"
    trained.model.save(path)
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc["routine"]["kind"] == "routine"
    back = ValveModel.load(path)
    assert back.routine == json.loads(json.dumps(trained.model.routine))
    assert (
        routine_detector(back.routine).to_dict()
        == routine_detector(sec := doc["routine"]).to_dict()
    )
    assert sec["report"] == trained.routine_report.to_dict()


def test_a_damaged_section_is_refused_naming_the_field(trained, tmp_path: Path) -> None:
    doc = trained.model.to_dict()
    path = tmp_path / "bad.json"
    for damage, field in (({"version": 9}, "routine.version"), ({"kind": "x"}, "routine.kind"),
                          ({"report": 3}, "routine.report")):  # fmt: skip
        path.write_text(json.dumps({**doc, "routine": {**doc["routine"], **damage}}), "utf-8")
        with pytest.raises(ModelFileError, match=field.replace(".", r"\.")):
            ValveModel.load(path)
    broken = {**trained.model.routine, "detector": {"kind": "x"}}
    with pytest.raises(ModelFileError, match=r"m\.json: field 'routine\.detector'"):
        routine_detector(broken, "m.json")


@pytest.mark.parametrize("name", ["model_v3_rule_physical.json", "model_v4_extra.json"])
def test_an_older_file_has_no_section(name: str) -> None:
    assert ValveModel.load(OLD / name).routine is None


def test_without_a_physical_fit_there_is_no_section(trained, train_loop, loop, as_dataset) -> None:
    from dataclasses import replace

    from valvewatch.data import Dataset, Mapping

    ds = as_dataset(loop(1200.0, 4))
    percent = Dataset(u=ds.u, y=ds.y, dt=ds.dt, time_s=ds.time_s,
                      input_map=Mapping(0.0, 100.0, "%"))  # fmt: skip
    t = train_loop(percent)
    assert t.physical is None and t.model.routine is None and t.routine_report is None
    assert "no physical fit" in t.routine_note
    assert replace(trained.model, routine=None).routine is None
