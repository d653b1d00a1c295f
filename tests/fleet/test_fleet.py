"""The fleet path: manifest checks, local and Dask runs (identical), failures, resuming,
and the simulated plant's faults found within the documented delay.

The tests on the trained 4-valve plant are in the slow tier: its training is most of this
file's time, and the fast tier covers the fleet with the other fleet tests."""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from valvewatch._errors import ParameterError
from valvewatch.cli import main
from valvewatch.fleet import (
    ManifestError,
    alarm_count,
    fleet_detect,
    fleet_train,
    read_manifest,
    run_jobs,
    simulate_fleet,
    valve_summary,
    windows_path,
)

FAST = {"sigmoids": "2", "starts": "1"}
N_VALVES = 4


@pytest.fixture(scope="module")
def plant(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A small plant trained and scored on local worker processes."""
    root = tmp_path_factory.mktemp("plant")
    simulate_fleet(N_VALVES, root, days=0.1, dt=1.0, manifest_options=FAST, rng=7)
    m = read_manifest(root / "manifest.csv")
    tr = fleet_train(m, root / "models", workers=2)
    assert [o.state for o in tr.outcomes] == ["done"] * N_VALVES, tr.outcomes
    de = fleet_detect(m, root / "models", root / "results", workers=2)
    assert [o.state for o in de.outcomes] == ["done"] * N_VALVES, de.outcomes
    return {"root": root, "manifest": root / "manifest.csv"}


def _weights(path: Path) -> dict:
    doc = json.loads(path.read_text())
    doc["training"].pop("seconds", None)  # wall-clock time of the fit, not a result
    for trial in doc["training"].get("order_search") or []:  # and of each order tried
        trial.pop("seconds", None)
    return doc


def _windows(results: Path, valve: str) -> pd.DataFrame:
    return pd.read_parquet(windows_path(results, valve))


@pytest.mark.parametrize("n_workers", [1, 2])
@pytest.mark.slow
def test_dask_cluster_gives_the_local_results_bit_for_bit(
    plant: dict[str, Path], tmp_path: Path, n_workers: int
) -> None:
    distributed = pytest.importorskip("distributed")
    m = read_manifest(plant["manifest"])
    with distributed.LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=False,
        dashboard_address=None,
        protocol="tcp://",
        host="127.0.0.1",
        scheduler_port=0,
    ) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        tr = fleet_train(m, tmp_path / "models", scheduler=addr)
        de = fleet_detect(m, tmp_path / "models", tmp_path / "results", scheduler=addr)
    assert all(o.state == "done" for o in tr.outcomes + de.outcomes)
    for v in m.valves:
        local = plant["root"] / "models" / f"{v.valve}.json"
        assert _weights(tmp_path / "models" / f"{v.valve}.json") == _weights(local)
        a, b = _windows(plant["root"] / "results", v.valve), _windows(tmp_path / "results", v.valve)
        pd.testing.assert_frame_equal(a, b, check_exact=True)
    sa = pd.read_parquet(plant["root"] / "results" / "summary.parquet")
    sb = pd.read_parquet(tmp_path / "results" / "summary.parquet")
    pd.testing.assert_frame_equal(sa, sb, check_exact=True)


@pytest.mark.slow
def test_degrading_valves_found_within_the_delay_and_healthy_ones_good(
    plant: dict[str, Path],
) -> None:
    truth = pd.read_csv(plant["root"] / "truth.csv").set_index("valve")
    summ = pd.read_parquet(plant["root"] / "results" / "summary.parquet").set_index("valve")
    assert (truth["fault"] != "none").any() and (truth["fault"] == "none").any()
    for valve, t in truth.iterrows():
        s = summ.loc[valve]
        if t["fault"] == "none":
            assert s["status"] == "Good", (valve, s.to_dict())
            assert s["status_code"] == 0
        else:
            assert s["status"] == "Maintenance required", (valve, s.to_dict())
            t0 = pd.Timestamp("2026-01-01T00:00:00Z").timestamp()
            delay = s["alarm_time_s"] - (t0 + t["onset_s"])
            # documented: the alarm comes after the onset and before the ramp's end
            assert 0 <= delay <= t["ramp_s"], (valve, delay)


@pytest.mark.slow
def test_windows_layout_and_residual_rms(plant: dict[str, Path]) -> None:
    ds = pd.read_parquet(plant["root"] / "results" / "windows")  # the partitioned dataset
    assert set(ds["valve"].astype(str)) == {f"V{i:03d}" for i in range(1, N_VALVES + 1)}
    w = _windows(plant["root"] / "results", "V001")
    assert (w["end"] - w["start"] == 160).all()
    assert np.allclose(w["ratio"], w["score"] / w["threshold"])
    # residual energy = sum of r^2 over the window: rms % = 100 sqrt(E_r / 160)
    assert np.allclose(w["residual_rms_pct"], 100 * np.sqrt(w["energy_residual"] / 160))
    assert (w["faulty"] == (w["score"] > w["threshold"])).all()
    assert str(w["start_time"].dtype) == "datetime64[us, UTC]"
    # the one window schema: the columns, in order, and each field's type
    from valvewatch.pipeline import WINDOW_COLUMNS, window_schema

    schema = pq.read_schema(windows_path(plant["root"] / "results", "V001"))
    assert schema.names == list(WINDOW_COLUMNS)
    assert schema.remove_metadata() == window_schema(WINDOW_COLUMNS)
    assert str(schema.field("verdict").type) == "string"
    assert str(schema.field("start_time").type) == "timestamp[us, tz=UTC]"


@pytest.mark.slow
def test_rerun_skips_current_valves_and_reruns_a_changed_one(
    plant: dict[str, Path], tmp_path: Path
) -> None:
    root = tmp_path / "p"
    shutil.copytree(plant["root"], root)
    m = read_manifest(root / "manifest.csv")
    again = fleet_detect(m, root / "models", root / "results", workers=1)
    assert [o.state for o in again.outcomes] == ["skipped"] * N_VALVES
    before = _windows(root / "results", "V002")
    f = root / "data" / "V002" / "day-000.parquet"
    st = f.stat()
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # the file "changed"
    third = fleet_detect(m, root / "models", root / "results", workers=1)
    states = {o.valve: o.state for o in third.outcomes}
    assert states.pop("V002") == "done"
    assert set(states.values()) == {"skipped"}
    pd.testing.assert_frame_equal(before, _windows(root / "results", "V002"), check_exact=True)
    (root / "results" / "windows" / "valve=V003" / "part-0.parquet").unlink()  # output lost
    fourth = fleet_detect(m, root / "models", root / "results", workers=1)
    assert {o.valve: o.state for o in fourth.outcomes}["V003"] == "done"


@pytest.mark.slow
def test_a_failing_valve_is_reported_and_the_others_run(
    plant: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "p"
    shutil.copytree(plant["root"], root)
    (root / "broken.csv").write_text("time_s,pressure_kpa,position\n0,50,0.5\n1,oops,0.5\n")
    with open(root / "manifest.csv", "a") as fh:
        fh.write("BROKEN,broken.csv,,,2,1\n")
    code = main(
        [
            "fleet",
            "detect",
            str(root / "manifest.csv"),
            "--models",
            str(root / "models"),
            "--out",
            str(root / "results"),
            "--workers",
            "2",
        ]
    )
    out, err = capsys.readouterr()
    assert code == 1
    assert "failed: BROKEN:" in err and "BROKEN" in out
    summ = pd.read_parquet(root / "results" / "summary.parquet").set_index("valve")
    assert summ.loc["BROKEN", "state"] == "failed" and summ.loc["BROKEN", "reason"]
    assert (summ.drop(index="BROKEN")["state"] == "done").all()


def test_manifest_reports_every_problem_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a.csv").write_text("time_s,pressure_kpa,position\n0,50,0.5\n")
    (tmp_path / "m.csv").write_text(
        "valve,path,input-range,false-alarm-rate,colour\n"
        "A,a.csv,,0.01,\n"
        "A,a.csv,20,0.01,\n"
        "B,nothing/*.csv,,2,\n"
        "C d,a.csv,,0.5,,extra\n"
    )
    code = main(["fleet", "train", str(tmp_path / "m.csv"), "--out", str(tmp_path / "models")])
    *err, last = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert not (tmp_path / "models").exists()  # nothing ran
    expected = [
        (":1:", "'colour'", "unknown column"),
        (":3:", "'valve'", "duplicate valve name"),
        (":3:", "'input-range'", "LO,HI"),
        (":4:", "'path'", "no file matches the glob"),
        (":4:", "'false-alarm-rate'", "fraction"),
        (":5:", "''", "more cells than columns"),
        (":5:", "'valve'", "letters, digits"),
    ]
    for (line, col, what), got in zip(expected, err, strict=True):
        assert line in got and col in got and what in got, got
    assert "7 problems in 4 lines" in last and "nothing was run" in last
    with pytest.raises(ManifestError) as info:
        read_manifest(tmp_path / "m.csv")
    assert len(info.value.problems) == 7


def test_scheduler_without_dask_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(ParameterError, match=r"pip install 'valvewatch\[fleet\]'"):
        run_jobs(len, [[1]], ["V1"], scheduler="tcp://127.0.0.1:8786")


def test_local_pool_reports_exceptions_per_item() -> None:
    outs = run_jobs(_reciprocal, [1.0, 0.0, 4.0], ["a", "b", "c"], workers=2)
    assert [o.state for o in outs] == ["done", "failed", "done"]
    assert outs[0].result == {"value": 1.0} and outs[2].result == {"value": 0.25}
    assert "ZeroDivisionError" in (outs[1].reason or "")


def _reciprocal(x: float) -> dict[str, float]:
    return {"value": 1 / x}


def test_persistence_rule_known_answers() -> None:
    # P[Bin(20, 0.01) >= 4] = 1.1e-4 > 0.01/540; P[>= 5] = 1.5e-5 <= 1.9e-5
    assert alarm_count(20, 0.01, 540, 0.01) == 5
    assert alarm_count(20, 0.01, 1, 0.01) == 3
    t = np.arange(100) * 160.0
    faulty = np.zeros(100, dtype=bool)
    faulty[[3, 40, 77]] = True  # scattered false alarms: Good
    s = valve_summary(faulty, faulty * 2.0, 1.0, t, 0.01)
    assert s["status"] == "Good" and s["first_fault_time_s"] == 3 * 160.0
    faulty[60:66] = True  # 6 in a row: rare at 1 %, but under half a block
    s = valve_summary(faulty, faulty * 2.0, 1.0, t, 0.01)
    assert s["status"] == "Good" and s["alarm_count"] == 10
    s = valve_summary(faulty, faulty * 2.0, 1.0, t, 0.01, min_fraction=0.0)
    assert s["status"] == "Maintenance required" and s["alarm_time_s"] == 60 * 160.0
    faulty[66:70] = True  # 10 in a row: flagged at the run's first window
    s = valve_summary(faulty, faulty * 2.0, 1.0, t, 0.01)
    assert s["status"] == "Maintenance required" and s["alarm_time_s"] == 60 * 160.0
    assert s["score_trend_per_day"] is not None


@pytest.mark.slow
def test_report_draws_the_plant(plant: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "plant.png"
    assert main(["fleet", "report", str(plant["root"] / "results"), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    truth = pd.read_csv(plant["root"] / "truth.csv")
    from valvewatch.fleet import plant_order

    order = plant_order(pd.read_parquet(plant["root"] / "results" / "summary.parquet"))
    faulty = set(truth.loc[truth["fault"] != "none", "valve"])
    assert set(order["valve"].iloc[: len(faulty)]) == faulty  # degrading valves first


def test_cli_simulate_writes_files_truth_and_a_ready_manifest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from valvewatch.fleet import PARAMETER_RANGES
    from valvewatch.pipeline import read_valve_record

    out = tmp_path / "plant"
    args = ["fleet", "simulate", "--valves", "5", "--days", "1.5", "--dt", "10"]
    assert main([*args, "--out", str(out), "--seed", "3"]) == 0
    assert "5 valves" in capsys.readouterr().out
    truth = pd.read_csv(out / "truth.csv")
    assert list(truth["valve"]) == ["V001", "V002", "V003", "V004", "V005"]
    assert 1 <= (truth["fault"] != "none").sum() <= 4
    for name, (lo, hi) in PARAMETER_RANGES.items():
        assert truth[name].between(lo, hi).all(), name
    m = read_manifest(out / "manifest.csv")
    row = m.valves[0]
    assert [Path(f).name for f in row.files] == ["day-000.parquet", "day-001.parquet"]
    rec = read_valve_record(row.files, row.read, valve=row.valve)
    assert rec.dated and rec.data.dt == 10.0 and rec.data.n_samples == 12960
    assert rec.time_s[0] == pd.Timestamp("2026-01-01T00:00:00Z").timestamp()
    assert len(rec.data.segments) == 2  # one per file
    f = truth[truth["fault"] != "none"].iloc[0]
    assert f["onset_s"] >= row.train.train_end  # faults start after the healthy span
    again = tmp_path / "again"
    assert main([*args, "--out", str(again), "--seed", "3"]) == 0
    pd.testing.assert_frame_equal(truth, pd.read_csv(again / "truth.csv"))


@pytest.mark.slow
def test_dask_worker_processes_give_the_local_windows(
    plant: dict[str, Path], tmp_path: Path
) -> None:
    """Real worker processes (processes=True): detection matches the local pool's."""
    distributed = pytest.importorskip("distributed")
    m = read_manifest(plant["manifest"])
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        protocol="tcp://",
        host="127.0.0.1",
        scheduler_port=0,
        worker_dashboard_address=None,
    ) as cluster:
        de = fleet_detect(
            m, plant["root"] / "models", tmp_path / "results", scheduler=cluster.scheduler_address
        )
    assert all(o.state == "done" for o in de.outcomes)
    for v in m.valves:
        a, b = _windows(plant["root"] / "results", v.valve), _windows(tmp_path / "results", v.valve)
        pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_a_failing_training_is_reported_and_a_foreign_model_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    t = np.arange(40.0)
    pd.DataFrame(
        {"time_s": t, "pressure_kpa": 20 + 80 * (t % 7) / 7, "position": (t % 7) / 7}
    ).to_csv(tmp_path / "short.csv", index=False)
    (tmp_path / "m.csv").write_text("valve,path\nSHORT,short.csv\n")
    models = tmp_path / "models"
    models.mkdir()
    (models / "SHORT.json").write_text("{}")  # a file fleet train did not write
    code = main(["fleet", "train", str(tmp_path / "m.csv"), "--out", str(models), "-q"])
    out, err = capsys.readouterr()
    assert code == 1
    assert "failed: SHORT:" in err and "0 of 1 valve ok" in out
    assert "not written by fleet train" in err
    assert (models / "SHORT.json").read_text() == "{}"  # kept: test_fleet_safety.py has
    # the stale model that fleet train wrote itself, removed
    assert not (models / "receipts" / "SHORT.json").exists()


def test_scheduler_from_the_environment_and_the_install_hint_on_the_cli(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from valvewatch.fleet import resolve_scheduler

    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    assert resolve_scheduler(None) is None
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://127.0.0.1:8786")
    assert resolve_scheduler(None) == "tcp://127.0.0.1:8786"
    assert resolve_scheduler("tcp://10.0.0.5:8786") == "tcp://10.0.0.5:8786"
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    (tmp_path / "a.csv").write_text("time_s,pressure_kpa,position\n0,50,0.5\n")
    (tmp_path / "m.csv").write_text("valve,path\nA,a.csv\n")
    code = main(["fleet", "train", str(tmp_path / "m.csv"), "--out", str(tmp_path / "o"), "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "pip install 'valvewatch[fleet]'" in err[0] and "127.0.0.1:8786" in err[0]


@pytest.mark.slow
def test_summary_carries_the_diagnosis_and_receipts_the_physical_fit(
    plant: dict[str, Path],
) -> None:
    summ = pd.read_parquet(plant["root"] / "results" / "summary.parquet").set_index("valve")
    assert str(summ["diagnosis_size"].dtype) == "float64"
    kinds = {"friction", "pressure_offset", "stroke_time", "time_constant", "sensor_bias",
             "sensor_gain", "healthy", "unknown"}  # fmt: skip
    for valve, s in summ.iterrows():
        if s["faulty"] == 0:
            assert pd.isna(s["diagnosis_fault"]) and pd.isna(s["diagnosis_size"]), valve
        else:
            assert s["diagnosis_fault"] in kinds, (valve, s["diagnosis_fault"])
    truth = pd.read_csv(plant["root"] / "truth.csv").set_index("valve")
    t0 = pd.Timestamp("2026-01-01T00:00:00Z").timestamp()
    for valve, t in truth.iterrows():
        s = summ.loc[valve]
        if t["fault"] != "none" and s["status"] != "Good":
            # the fitted onset, from the data that begin one window before the first
            # faulty one: at most that window early, and before the fault's ramp ended
            assert s["diagnosis_fault"] == t["fault"], (valve, s.to_dict())
            early = t0 + t["onset_s"] - s["diagnosis_onset_time_s"]
            assert -t["ramp_s"] <= early <= 160 * 1.0, (valve, s.to_dict())  # dt 1 s
            assert s["diagnosis_onset_time"].timestamp() == s["diagnosis_onset_time_s"]
    for valve, t in truth.iterrows():
        receipt = json.loads((plant["root"] / "models" / "receipts" / f"{valve}.json").read_text())
        result = receipt["result"]
        assert abs(result["friction_pct"] - 100 * t["friction"]) < 0.5, (valve, result)
        fit = json.loads((plant["root"] / "models" / f"{valve}.json").read_text())["physical"]
        assert fit["stroke_time_s"] == result["stroke_time_s"]
        lo, hi = fit["stroke_time_interval_s"]  # wide where the stem never reaches its limit
        close = abs(result["stroke_time_s"] / t["stroke_time_s"] - 1) < 0.1
        assert close or lo <= t["stroke_time_s"] <= hi, valve


@pytest.mark.slow
def test_windows_carry_the_verdicts_detect_gives(plant: dict[str, Path]) -> None:
    """The fleet judges a valve's record as ``detect`` does: with the model's routine
    section its verdicts, counted in the summary's not_judged and judged_fraction."""
    from valvewatch.model import ValveModel
    from valvewatch.pipeline import VERDICTS, detect_record, read_valve_record

    m = read_manifest(plant["manifest"])
    summ = pd.read_parquet(plant["root"] / "results" / "summary.parquet").set_index("valve")
    for row in m.valves:
        valve = ValveModel.load(plant["root"] / "models" / f"{row.valve}.json")
        assert valve.routine is not None  # fleet train writes the routine section
        rec = read_valve_record(row.files, row.read)
        found = detect_record(valve, rec.data, on_time_axis=False, routine=True)
        w = _windows(plant["root"] / "results", row.valve)
        assert w["verdict"].tolist() == list(found.verdicts)
        assert set(w["verdict"]) <= set(VERDICTS)
        assert (w["faulty"] == (w["verdict"] == "faulty")).all()
        judged = w["verdict"].isin(["normal", "faulty"])
        s = summ.loc[row.valve]
        assert s["not_judged"] == int((~judged).sum())
        assert s["judged_fraction"] == pytest.approx(judged.mean())
