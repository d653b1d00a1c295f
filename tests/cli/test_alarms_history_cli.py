"""`valvewatch alarms` and `valvewatch history` on a store, through main([...])."""

from __future__ import annotations

import io
import json
from dataclasses import replace

import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.live import NE107, Store, Window, WindowRecord, step

T0 = 1_797_292_800.0  # 2026-12-15T00:00:00Z


def _rec(seq, faulty, status):
    return WindowRecord(
        seq, T0 + 16.0 * (seq - 1), T0 + 16.0 * seq, 1.0, 2.0, 0.5, 0.1 * seq, 0.35, 0.5, faulty,
        status,
    )  # fmt: skip


@pytest.fixture
def store(tmp_path):
    path = tmp_path / "store"
    with Store(path, create=True) as s:
        for valve, pattern in (("V001", "NFF"), ("V002", "NNN")):
            with s.transaction(valve) as tx:
                a = tx.state.alarm
                recs = []
                for k, c in enumerate(pattern, start=1):
                    a, tr = step(a, Window(T0 + 16.0 * k, c == "F"))
                    tx.add_transitions(tr)
                    st = NE107.MAINTENANCE_REQUIRED if a.active else NE107.NORMAL
                    recs.append(_rec(k, c == "F", st))
                tx.add_windows(recs)
                tx.state = replace(tx.state, alarm=a, status=recs[-1].status)
    return str(path)


def test_alarms_lists_only_non_normal(store, capsys):
    assert main(["alarms", store, "--json"]) == 0
    (a,) = json.loads(capsys.readouterr().out)["alarms"]
    assert a["valve"] == "V001" and a["state"] == "unacknowledged"
    assert a["raised_at"] == "2026-12-15T00:00:48.000000+00:00"
    assert a["status"] == "maintenance_required" and a["status_code"] == 4
    assert main(["alarms", store]) == 0
    out = capsys.readouterr().out
    assert out.startswith("V001") and "unacknowledged" in out and "V002" not in out


def test_ack_then_shelve(store, capsys):
    assert main(["alarms", "ack", store, "V001", "--by", "op1"]) == 0
    assert "unacknowledged -> acknowledged" in capsys.readouterr().out
    assert main(["alarms", "ack", store, "V001"]) == 0  # nothing more to acknowledge
    assert "nothing to ack" in capsys.readouterr().err
    assert main(["alarms", "shelve", store, "V001", "--for", "8h", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["state"] == "shelved" and d["transitions"][0]["cause"] == "shelved for 8 h"
    with Store(store) as s:
        st = s.state("V001")
        assert st.alarm.shelved_until - st.alarm.last_time == 8 * 3600
        assert st.status is NE107.CHECK_FUNCTION
        assert [e.by for e in s.journal("V001")][-2:] == ["op1", ""]
    assert main(["alarms", "unshelve", store, "V001"]) == 0
    assert "shelved -> unacknowledged" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["alarms", "NOPE"], "not a valvewatch store"),
        (["alarms", "ack", "{store}", "V009"], "no valve 'V009'"),
        (["alarms", "shelve", "{store}", "V001", "--for", "8 parsecs"], "expected a duration"),
        (["alarms", "shelve", "{store}", "V001"], "needs --for"),
        (["alarms", "shelve", "{store}", "V001", "--for", "8d"], "at most 604800 s"),
        (["alarms", "shelve", "{store}", "V001", "--for", "1e308"], "at most 604800 s"),
        (["alarms", "ack", "{store}"], "needs STORE VALVE"),
        (["alarms", "ack", "{store}", "V001", "--for", "1h"], "--for goes only with"),
        (["alarms", "{store}", "extra"], "unknown action"),
        (["history", "{store}", "V009"], "no valve 'V009'"),
        (["history", "{store}", "--since", "yesterday"], "expected a date-time"),
        (["history", "{store}", "--since", "99999999999999"], "years 1..9999"),
        (["history", "{store}", "--since", "99999999999999999999s"], "years 1..9999"),
        (["history", "{store}", "--since", "0001-01-01T00:00:00+14:00"], "years 1..9999"),
        (["history", "{store}", "--until", "9999-12-31T23:59:59-14:00"], "years 1..9999"),
        (["history", "NOPE"], "not a valvewatch store"),
        (["alarms", "ack", "{store}", "bad/name"], "valve name"),
    ],
)
def test_errors_are_one_line_exit_2(store, tmp_path, capsys, argv, message, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [a.replace("{store}", store) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and message in err and "Traceback" not in err


def test_history_json_csv_and_since(store, capsys):
    assert main(["history", store, "V001", "--json"]) == 0
    w = json.loads(capsys.readouterr().out)["windows"]
    assert [x["seq"] for x in w] == [1, 2, 3]
    assert {"valve", "start_time", "end_time", "score", "threshold", "residual_rms_pct"} <= set(
        w[0]
    )
    assert w[0]["start_time"] == "2026-12-15T00:00:00.000000+00:00"
    assert [x["faulty"] for x in w] == [False, True, True]
    assert [x["status"] for x in w] == ["normal", "normal", "maintenance_required"]
    assert main(["history", store, "--csv", "--since", "2026-12-15T00:00:40"]) == 0
    df = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert df[["valve", "seq"]].values.tolist() == [["V001", 3], ["V002", 3]]
    assert main(["history", store]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 7 and "verdict" in lines[0] and "NE 107 status" in lines[0]
    assert "FAULTY" in lines[2] and "Good" in lines[1]  # NE 107's words, not the keys
    assert main(["history", store, "--since", "1h"]) == 0  # relative to now: nothing
    assert capsys.readouterr().out.strip() == "no windows"


def test_history_shows_a_window_not_judged_by_its_verdict(tmp_path, capsys):
    path = tmp_path / "store"
    with Store(path, create=True) as s, s.transaction("V001") as tx:
        hole = replace(_rec(2, False, NE107.CHECK_FUNCTION), verdict="signal problem")
        tx.add_windows([_rec(1, False, NE107.NORMAL), hole, _rec(3, True, NE107.NORMAL)])
    assert main(["history", str(path), "--json"]) == 0
    w = json.loads(capsys.readouterr().out)["windows"]
    assert [x["verdict"] for x in w] == ["normal", "signal problem", "faulty"]
    assert main(["history", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert " ok " in lines[1] and "signal problem" in lines[2] and "FAULTY" in lines[3]
