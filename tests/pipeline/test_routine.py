"""``detect`` with a model's ``routine`` section: every window one of DESIGN.md's five
verdicts, only ``faulty`` windows raising the record's alarm.

Known answers on closed-loop records of the simulator (the fixtures of conftest.py):
spikes and a frozen stretch are signal problems, never faults; a record driven above the
trained range is outside the trained envelope; a valve that never moves gives not enough
excitation; a friction fault in a moving record is faulty; a fresh healthy hour raises no
alarm. Without the section, or with a rule given instead of the stored one, the rule's
two verdicts are given.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from valvewatch.cli import main
from valvewatch.closedloop import SetpointSchedule
from valvewatch.data import Dataset
from valvewatch.detection import VERDICTS
from valvewatch.pipeline import detect_record, routine_detector
from valvewatch.valve import FaultSpec


def _judge(as_dataset, trained, rec):
    return detect_record(trained.model, as_dataset(rec), routine=True)


def test_spikes_and_a_frozen_stretch_are_signal_problems_never_faults(
    trained, loop, as_dataset
) -> None:
    rec = loop(3600.0, 11, spike_fraction=0.01, frozen_per_hour=2.0, frozen_s=60.0)
    found = _judge(as_dataset, trained, rec)
    w = found.routine.windows
    frozen = np.asarray(rec.frozen, dtype=bool)
    assert frozen.sum() >= 60
    hit = [i for i, (a, b) in enumerate(w.bounds) if frozen[a:b].sum() >= 0.2 * (b - a)]
    assert hit, "a frozen stretch covers at least a fifth of some window"
    assert all(w.verdict[i] == "signal problem" for i in hit)
    assert "faulty" not in w.verdict
    assert not found.result.faulty.any()
    assert found.summary()["routine"]["signal_problem"] == w.verdict.count("signal problem")


def test_a_record_above_the_trained_range_is_outside_the_envelope(
    loop, as_dataset, train_loop
) -> None:
    # trained on setpoints 40..60 % reached by ramps (no output kicks): stem 0.3..0.7
    narrow = SetpointSchedule(low=40.0, high=60.0, ramp_s=120.0)
    ds = as_dataset(loop(3600.0, 2, setpoint=narrow))
    t = train_loop(ds)
    band = routine_detector(t.model.routine).envelope.position_band
    assert band[1] < 0.9
    high = SetpointSchedule(start=95.0, interval_s=None)
    found = _judge(as_dataset, t, loop(1600.0, 5, setpoint=high, load=0.0))
    v = found.routine.windows.verdict
    assert v.count("outside the trained envelope") >= len(v) - 1  # the first: settling
    assert not found.result.faulty.any()
    inside = _judge(as_dataset, t, loop(1600.0, 5, setpoint=narrow))
    assert "outside the trained envelope" not in inside.routine.windows.verdict


def test_a_valve_that_never_moves_gives_not_enough_excitation(trained, loop, as_dataset) -> None:
    still = SetpointSchedule(start=50.0, interval_s=None)
    found = _judge(as_dataset, trained, loop(1600.0, 6, setpoint=still, load=0.0))
    v = found.routine.windows.verdict
    assert v[1:] == ("not enough excitation",) * (len(v) - 1)
    s = found.summary()["routine"]
    assert s["not_judged"] >= len(v) - 1 and s["not_enough_excitation"] == s["not_judged"]
    assert not found.result.faulty.any()


def test_a_friction_fault_in_a_moving_record_is_faulty(trained, loop, as_dataset) -> None:
    found = _judge(as_dataset, trained, loop(3600.0, 8, faults=[FaultSpec("friction", 0.07)]))
    w = found.routine.windows
    can = w.can_show["friction"] & w.judged
    assert can.sum() >= 10
    assert w.faulty[can].mean() >= 0.9
    assert found.result.faulty.any()
    assert found.summary()["faulty"] == int(w.faulty.sum())
    assert found.diagnosis.diagnosis is not None


def test_a_fresh_healthy_record_raises_no_alarm(trained, loop, as_dataset) -> None:
    found = _judge(as_dataset, trained, loop(3600.0, 9))
    v = found.routine.windows.verdict
    assert set(v) <= set(VERDICTS)
    assert v.count("faulty") <= 1  # 22 windows at a stated 1 %
    assert found.summary()["routine"]["judged_fraction"] >= 0.8


def test_without_the_section_the_rule_gives_the_verdicts(trained, loop, as_dataset) -> None:
    rec = as_dataset(loop(1200.0, 7))
    plain = detect_record(trained.model.replace(routine=None), rec, routine=True)
    rule = detect_record(trained.model, rec)
    assert plain.routine is None and rule.routine is None
    assert plain.windows() == rule.windows()
    assert {w["verdict"] for w in plain.windows()} <= {"normal", "faulty"}
    assert "routine" not in plain.summary()


def test_another_sample_time_gets_the_rule_and_a_warning(trained, loop, as_dataset) -> None:
    rec = loop(1200.0, 7)
    ds = as_dataset(rec)
    other = Dataset(u=ds.u, y=ds.y, dt=2.0, time_s=2.0 * np.arange(ds.n_samples))
    found = detect_record(trained.model, other, routine=True)
    assert found.routine is None
    assert found.warning is not None and "routine-data verdicts" in found.warning


def test_detect_prints_the_five_verdicts_in_table_json_and_csv(
    trained, tmp_path: Path, capsys: pytest.CaptureFixture[str], loop
) -> None:
    model = tmp_path / "m.json"
    trained.model.replace(data_mapping=None).save(model)
    rec = loop(1600.0, 6, setpoint=SetpointSchedule(start=50.0, interval_s=None), load=0.0)
    data = tmp_path / "still.csv"
    rec.to_frame().to_csv(data, index=False, float_format="%.10g")
    assert main(["detect", str(model), str(data)]) == 0
    text = capsys.readouterr().out
    assert "not enough excitation" in text and "not judged:" in text
    assert main(["detect", str(model), str(data), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    words = [w["verdict"] for w in doc["windows"]]
    assert "not enough excitation" in words
    assert doc["summary"]["routine"]["not_judged"] == sum(w != "normal" for w in words)
    table = tmp_path / "w.csv"
    assert main(["detect", str(model), str(data), "--csv", str(table)]) == 0
    capsys.readouterr()
    import pandas as pd

    assert pd.read_csv(table)["verdict"].tolist() == words


def test_a_damaged_routine_section_is_one_line_naming_the_file_and_field(
    trained, tmp_path: Path, capsys: pytest.CaptureFixture[str], loop
) -> None:
    model = tmp_path / "m.json"
    trained.model.replace(data_mapping=None).save(model)
    doc = json.loads(model.read_text(encoding="utf-8"))
    del doc["routine"]["detector"]["fit"]
    model.write_text(json.dumps(doc), encoding="utf-8")
    data = tmp_path / "r.csv"
    loop(1200.0, 7).to_frame().to_csv(data, index=False, float_format="%.10g")
    assert main(["detect", str(model), str(data), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(model) in err[0] and "routine.detector" in err[0]
    assert "Traceback" not in err[0]
