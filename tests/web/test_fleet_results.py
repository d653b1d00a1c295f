"""The dashboard over a fleet results directory (``fleet detect --out``) and its errors."""

from __future__ import annotations

import os
import shutil

import pandas as pd
import pytest

pytest.importorskip("starlette", reason="the web extra is not installed")
from starlette.testclient import TestClient

from valvewatch._errors import DataError
from valvewatch.cli import main
from valvewatch.fleet import windows_path
from valvewatch.web import create_app
from valvewatch.web._fleet_source import FleetResultsReader


@pytest.fixture
def results(fleet_results, tmp_path):
    """A copy of the session's results, free to change."""
    return shutil.copytree(fleet_results, tmp_path / "results")


@pytest.fixture
def client(results):
    return TestClient(create_app(results), raise_server_exceptions=False)


def _windows(results, valve):
    return pd.read_parquet(results / "windows" / f"valve={valve}" / "part-0.parquet")


def test_the_fleet_is_the_summary_with_each_valves_last_window(client, results):
    summary = pd.read_parquet(results / "summary.parquet").set_index("valve")
    d = client.get("/api/valves").json()
    by = {v["valve"]: v for v in d["valves"]}
    assert sorted(by) == sorted(summary.index) == ["V001", "V002", "V003"]
    for name, v in by.items():
        s = summary.loc[name]
        assert v["status_code"] == int(s["status_code"]) and v["status_label"] == s["status"]
        assert v["windows"] == int(s["windows"]) and v["faulty"] == int(s["faulty"])
        last = _windows(results, name).iloc[-1]
        w = v["last_window"]
        assert w["end_unix"] == float(last["end_time_s"]) and w["seq"] == int(s["windows"])
        assert (w["score"], w["threshold"]) == (float(last["score"]), float(last["threshold"]))
        assert w["residual_rms_pct"] == pytest.approx(float(last["residual_rms_pct"]))
        assert v["alarm_state"] is None  # a batch result has no alarm
    # the simulated plant's faulty valve is flagged, with the summary's diagnosis
    v3 = by["V003"]
    assert v3["status"] == "maintenance_required"
    assert v3["diagnosis"]["fault"] == summary.loc["V003", "diagnosis_fault"]
    assert by["V001"]["status"] == "normal" and by["V001"]["diagnosis"] is None


def test_a_valves_windows_are_its_scores_against_the_threshold(client, results):
    w = _windows(results, "V003")
    d = client.get("/api/valves/V003/windows?points=1000").json()
    assert d["windows"] == len(w) == d["points"] and d["decimated"] is False
    assert d["t"] == w["end_time_s"].tolist()
    assert d["score"]["max"] == w["score"].tolist()
    assert d["threshold"]["min"] == w["threshold"].tolist()
    assert d["faulty"] == w["faulty"].tolist()
    few = client.get("/api/valves/V003/windows?points=5").json()
    assert few["points"] <= 5 and sum(few["count"]) == len(w)
    assert max(few["score"]["max"]) == w["score"].max()
    page = client.get("/valves/V003")
    assert page.status_code == 200 and "results.js" in page.text
    assert "Diagnosis" in page.text and "no alarm history and no actions" in page.text
    one = client.get("/api/valves/V003").json()
    assert one["summary"]["windows"] == len(w) and one["diagnosis_note"]


def test_the_alarm_list_says_results_have_none_and_actions_are_refused(client):
    d = client.get("/api/alarms").json()
    assert d["alarms"] == [] and "has no alarms" in d["note"]
    page = client.get("/alarms")
    assert page.status_code == 200 and "batch result" in page.text
    for act in ("ack", "shelve", "unshelve"):
        r = client.post(f"/api/alarms/V003/{act}", json={"for": "1h"} if act == "shelve" else {})
        assert r.status_code == 403 and "read-only" in r.json()["error"]
    assert client.get("/api/valves/V009").status_code == 404
    assert "fleet results have no valve 'V009'" in client.get("/api/valves/V009").json()["error"]
    assert "fleet results, read-only" in client.get("/").text


def test_a_new_detect_run_is_read_again(results):
    reader = FleetResultsReader(results)
    before = {v["valve"]: v for v in reader.fleet(0.0)}
    assert before["V002"]["status"] == "normal"
    s = pd.read_parquet(results / "summary.parquet")
    s.loc[s["valve"] == "V002", ["status", "status_code"]] = ["Maintenance required", 4]
    s.to_parquet(results / ".new.parquet")
    os.replace(results / ".new.parquet", results / "summary.parquet")  # as detect writes it
    after = {v["valve"]: v for v in reader.fleet(0.0)}
    assert after["V002"]["status"] == "maintenance_required"
    # a valve whose processing failed has no NE 107 status: shown as not scored, with why
    s.loc[s["valve"] == "V001", ["state", "reason", "status", "status_code"]] = [
        "failed", "cannot read day-000.parquet", None, None,
    ]  # fmt: skip
    s.to_parquet(results / ".new.parquet")
    os.replace(results / ".new.parquet", results / "summary.parquet")
    v1 = {v["valve"]: v for v in reader.fleet(0.0)}["V001"]
    assert (v1["status"], v1["status_label"], v1["last_window"]) == ("none", "Not scored", None)
    assert v1["reasons"] == ["cannot read day-000.parquet"]


def _serve_error(path, capsys):
    assert main(["serve", str(path), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


def test_neither_a_store_nor_results_is_one_line_exit_2(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    err = _serve_error(tmp_path / "empty", capsys)
    assert "neither a valvewatch store" in err and "summary.parquet" in err
    assert "does not exist" in _serve_error(tmp_path / "nothing", capsys)
    (tmp_path / "f.txt").write_text("x")
    assert "is a file" in _serve_error(tmp_path / "f.txt", capsys)


def test_damaged_results_are_one_line_exit_2(results, capsys):
    summary = results / "summary.parquet"
    good = summary.read_bytes()
    summary.write_bytes(good[: len(good) // 2])
    err = _serve_error(results, capsys)
    assert "summary.parquet: not a readable fleet summary" in err
    pd.read_parquet(pd.io.common.BytesIO(good)).drop(columns=["status_code"]).to_parquet(summary)
    assert "no column 'status_code'" in _serve_error(results, capsys)
    s = pd.read_parquet(pd.io.common.BytesIO(good))
    s.loc[0, "valve"] = "../x"
    s.to_parquet(summary)
    assert "bad valve name '../x'" in _serve_error(results, capsys)


def test_the_layout_read_is_the_one_fleet_writes(results):
    for v in ("V001", "V003"):
        assert windows_path(results, v).is_file()


def test_a_window_table_without_residual_rms_shows_none(results):
    p = windows_path(results, "V002")
    w = pd.read_parquet(p).drop(columns=["residual_rms_pct"])
    w.to_parquet(p)
    reader = FleetResultsReader(results)
    v2 = {v["valve"]: v for v in reader.fleet(0.0)}["V002"]
    assert v2["last_window"]["residual_rms_pct"] is None
    assert v2["last_window"]["score"] == float(w["score"].iloc[-1])
    d = reader.windows("V002", None, None, 1000)
    assert d["residual_rms_pct"]["max"] == [None] * len(w)
    pd.read_parquet(p).drop(columns=["score"]).to_parquet(p)
    with pytest.raises(DataError, match="no column 'score'"):
        FleetResultsReader(results).fleet(0.0)
