"""``valvewatch alarms export``: an alarm store's notifications as JSON or CSV, atomically."""

from __future__ import annotations

import csv
import json
from dataclasses import replace

import pytest

from valvewatch.cli import main
from valvewatch.live import Store
from valvewatch.live.alarms import AlarmState, Transition, initial_status
from valvewatch.live.store import NOTIFICATION_FIELDS

T0 = 1.8e9


@pytest.fixture
def store(tmp_path):
    path = tmp_path / "s"
    ranked = json.dumps([{"fault": "friction", "size": 10.2, "unit": "% of stroke"}])
    raise_ = Transition(
        T0,
        AlarmState.NORMAL,
        AlarmState.UNACKNOWLEDGED,
        "2 of the last 2 windows faulty (on-delay)",
        "window",
        diagnosis="friction rose from 5.0 % to about 10.2 % of stroke (probability 0.99)",
        ranked=ranked,
        condition="friction rose from 5.0 % to about 10 % of stroke",
        action="check the packing, lubricate the stem",
        onset=T0 - 30.0,
        fault="friction",
    )
    with Store(path, create=True, monitor=True) as s, s.transaction("V002") as tx:
        tx.add_transitions([raise_])
        a = replace(initial_status(), state=AlarmState.UNACKNOWLEDGED, active=True)
        tx.state = replace(tx.state, alarm=replace(a, raised_at=T0, latched=True))
    return path


def test_export_json_and_csv_carry_cause_action_onset(store, tmp_path, capsys):
    out = tmp_path / "a.json"
    assert main(["alarms", "export", str(store), "--format", "json", "--out", str(out)]) == 0
    (a,) = json.loads(out.read_text())["alarms"]
    assert list(a) == list(NOTIFICATION_FIELDS)
    assert a["valve"] == "V002" and a["state"] == "unacknowledged"
    assert a["cause"] == "friction rose from 5.0 % to about 10 % of stroke"
    assert a["action"] == "check the packing, lubricate the stem"
    assert a["detail"] == "2 of the last 2 windows faulty (on-delay)"
    assert a["onset"].startswith("2027-01-15T07:59:30")
    assert (a["fault"], a["size"], a["unit"]) == ("friction", 10.2, "% of stroke")
    out_csv = tmp_path / "a.csv"
    assert main(["alarms", "export", str(store), "--format", "csv", "--out", str(out_csv)]) == 0
    (row,) = list(csv.DictReader(out_csv.open()))
    assert tuple(row) == NOTIFICATION_FIELDS and row["action"] == a["action"]
    assert row["shelved_until"] == ""
    assert "wrote 1 alarm to" in capsys.readouterr().err


def test_export_refuses_an_existing_file_without_force(store, tmp_path, capsys):
    out = tmp_path / "a.csv"
    out.write_text("keep me")
    assert main(["alarms", "export", str(store), "--format", "csv", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "already exists" in err and "--force" in err and len(err.strip().splitlines()) == 1
    assert out.read_text() == "keep me"
    assert (
        main(["alarms", "export", str(store), "--format", "csv", "--out", str(out), "--force"]) == 0
    )
    assert out.read_text().startswith("valve,state,priority")


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["alarms", "export", "S"], "--out FILE"),
        (["alarms", "S", "--out", "x.json"], "only with 'export'"),
        (["alarms", "export", "S", "--format", "xml", "--out", "x"], "--format"),
    ],
)
def test_bad_export_arguments_are_one_line_errors(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


def test_the_alarm_list_prints_cause_action_and_onset(store, capsys):
    assert main(["alarms", str(store)]) == 0
    out = capsys.readouterr().out
    assert "(2 of the last 2 windows faulty (on-delay))" in out
    assert "cause: friction rose from 5.0 % to about 10 % of stroke" in out
    assert "action: check the packing, lubricate the stem" in out
    assert "onset: 2027-01-15T07:59:30" in out
