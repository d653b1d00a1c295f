"""``fleet loop-check`` over a manifest of loops: the fleet's verdicts are check_loop's,
shared oscillations are check_loops', bad manifests and broken files, re-runs, the report."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch._errors import DataError
from valvewatch.cli import main
from valvewatch.data import LoopRecord, read_loop
from valvewatch.fleet import (
    LOOP_RESULT_COLUMNS,
    TRACE_COLUMNS,
    ManifestError,
    fleet_loop_check,
    loop_trace_path,
    loops_path,
    read_loop_manifest,
    read_loop_trace,
    write_report,
)
from valvewatch.fleet._loop_trace import kept_samples, trace_table
from valvewatch.loops import SimulatedCase, check_loop, check_loops, simulated_case

#: Two flow loops with a sticking valve (Choudhury's model, S and J in % of span), one
#: healthy under aggressive tuning, one healthy under an outside oscillating load.
CASES = {
    "FIC-ST1": SimulatedCase("flow", "stiction", 5.0, 2.0, "choudhury", 11),
    "FIC-ST2": SimulatedCase("flow", "stiction", 3.0, 0.0, "choudhury", 12),
    "FIC-OK1": SimulatedCase("flow", "aggressive", 0.0, 0.0, "choudhury", 13),
    "FIC-OK2": SimulatedCase("flow", "outside", 0.0, 0.0, "choudhury", 14),
}


def _write(rec: LoopRecord, path: Path) -> None:
    frame = pd.DataFrame({"time_s": rec.time_s, "OP": rec.op, "PV": rec.pv, "SP": rec.sp})
    frame.to_csv(path, index=False)


@pytest.fixture(scope="module")
def plant(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The simulated loops as CSV files (the outside-load loop twice: a shared
    oscillation), their manifest, and one run of fleet loop-check on two workers."""
    root = tmp_path_factory.mktemp("loops")
    (root / "data").mkdir()
    for name, case in CASES.items():
        _write(simulated_case(case), root / "data" / f"{name}.csv")
    shutil.copy(root / "data" / "FIC-OK2.csv", root / "data" / "FIC-OK2B.csv")
    rows = [f"{n},data/{n}.csv,flow" for n in (*CASES, "FIC-OK2B")]
    (root / "manifest.csv").write_text("loop,path,loop-type\n" + "\n".join(rows) + "\n")
    run = fleet_loop_check(read_loop_manifest(root / "manifest.csv"), root / "res", workers=2)
    assert [o.state for o in run.outcomes] == ["done"] * 5, run.outcomes
    return {"root": root, "manifest": root / "manifest.csv", "res": root / "res"}


def _files(plant: dict[str, Path]) -> dict[str, Path]:
    return {n: plant["root"] / "data" / f"{n}.csv" for n in (*CASES, "FIC-OK2B")}


def test_verdicts_equal_check_loop_on_each_file(plant: dict[str, Path]) -> None:
    table = pd.read_parquet(loops_path(plant["res"])).set_index("loop")
    assert list(table.reset_index().columns) == list(LOOP_RESULT_COLUMNS)
    for name, path in _files(plant).items():
        c = check_loop(read_loop(path, loop_type="flow"))
        row = table.loc[name]
        assert row["state"] == "done"
        assert row["stiction"] == c.verdict.verdict, name
        assert row["probability"] == pytest.approx(c.verdict.probability, abs=1e-12)
        assert row["oscillation"] == c.oscillation.present
        assert row["travel_pct"] == pytest.approx(c.health.travel_pct)
        assert row["reversals"] == c.health.reversals
        if c.size_pct is None:
            assert pd.isna(row["size_pct"])
        else:
            assert row["size_pct"] == pytest.approx(c.size_pct)
            assert row["slip_jump_pct"] == pytest.approx(c.slip_jump_pct)
            assert (row["size_low_pct"], row["size_high_pct"]) == pytest.approx(c.interval_pct)
        assert json.loads(row["methods"]) == [m.to_dict() for m in c.methods]


def test_known_stiction_found_and_healthy_loops_not_called(plant: dict[str, Path]) -> None:
    table = pd.read_parquet(loops_path(plant["res"])).set_index("loop")
    for name, case in CASES.items():
        called = table.loc[name, "stiction"] == "stiction"
        assert called == case.stiction, (name, table.loc[name, "stiction"])
    assert table.loc["FIC-ST1", "size_pct"] == pytest.approx(5.0, abs=1.5)


def test_shared_oscillations_are_those_check_loops_finds(plant: dict[str, Path]) -> None:
    names = list(_files(plant))
    checks = check_loops([read_loop(p, loop_type="flow") for p in _files(plant).values()])
    table = pd.read_parquet(loops_path(plant["res"])).set_index("loop")
    assert table.loc["FIC-OK2", "oscillation_source"] == "shared"
    assert table.loc["FIC-OK2", "shared_with"] == "FIC-OK2B"
    for name, c in zip(names, checks, strict=True):
        assert table.loc[name, "oscillation_source"] == c.oscillation_source, name
        shared = table.loc[name, "shared_with"]
        assert len(shared.split(",") if shared else []) == len(c.shared_with), name


def test_rerun_skips_current_loops_and_reruns_a_changed_file(
    plant: dict[str, Path], tmp_path: Path
) -> None:
    root = tmp_path / "copy"
    shutil.copytree(plant["root"], root)  # times kept: receipts stay valid
    m = read_loop_manifest(root / "manifest.csv")
    again = fleet_loop_check(m, root / "res", workers=1)
    assert [o.state for o in again.outcomes] == ["skipped"] * 5
    before = pd.read_parquet(loops_path(plant["res"]))
    pd.testing.assert_frame_equal(pd.read_parquet(loops_path(root / "res")), before)
    changed = root / "data" / "FIC-OK1.csv"
    changed.write_text(changed.read_text() + "")  # same content, a new modification time
    os.utime(changed, ns=(1, 1))
    third = fleet_loop_check(m, root / "res", workers=1)
    states = {o.valve: o.state for o in third.outcomes}
    assert states.pop("FIC-OK1") == "done"
    assert set(states.values()) == {"skipped"}


def test_each_loops_trace_is_its_record(plant: dict[str, Path]) -> None:
    """A record shorter than the trace's bound is kept whole: time, OP, PV, SP as read,
    and the PV's rate of change per s."""
    for name, path in _files(plant).items():
        rec = read_loop(path)
        tr = read_loop_trace(plant["res"], name)
        assert tr is not None and tuple(tr.frame.columns) == TRACE_COLUMNS
        f = tr.frame
        assert tr.unix is False  # the simulated records have no date-times
        assert f["sample"].tolist() == list(range(rec.op.size))
        assert f["time_s"].tolist() == pytest.approx(rec.time_s.tolist())
        assert f["op"].tolist() == rec.op.tolist() and f["pv"].tolist() == rec.pv.tolist()
        assert f["sp"].tolist() == rec.sp.tolist() and f["auto"].all()
        rate = np.diff(rec.pv) / np.diff(rec.time_s)
        assert np.isnan(f["pv_rate"].iloc[0])
        assert f["pv_rate"].iloc[1:].tolist() == pytest.approx(rate.tolist())


def test_a_long_records_trace_keeps_each_stretchs_extremes() -> None:
    rng = np.random.default_rng(0)
    n, limit = 50_000, 4000
    op, pv = rng.normal(size=n).cumsum(), rng.normal(size=n)
    pv[12_345] = 99.0  # a single spike survives
    k = kept_samples(op, pv, limit)
    assert k.size <= limit and np.all(np.diff(k) > 0) and 12_345 in k
    assert op.argmax() in k and op.argmin() in k and pv.argmin() in k
    rec = LoopRecord(op=op, pv=pv, dt=1.0, time_start="2026-12-15T10:00:00")
    t = trace_table(rec, limit).to_pandas()
    assert t["sample"].tolist() == k.tolist() and t["pv"].tolist() == pv[k].tolist()
    assert t["time_s"].iloc[0] == pd.Timestamp("2026-12-15T10:00:00Z").timestamp()
    assert t["time_s"].tolist() == pytest.approx((t["time_s"].iloc[0] + k).tolist())


def test_results_without_traces_are_checked_again_for_them(
    plant: dict[str, Path], tmp_path: Path
) -> None:
    root = tmp_path / "copy"
    shutil.copytree(plant["root"], root)
    loop_trace_path(root / "res", "FIC-ST2").unlink()  # as results of an older version
    again = fleet_loop_check(read_loop_manifest(root / "manifest.csv"), root / "res", workers=1)
    states = {o.valve: o.state for o in again.outcomes}
    assert states.pop("FIC-ST2") == "done" and set(states.values()) == {"skipped"}
    assert loop_trace_path(root / "res", "FIC-ST2").is_file()


def test_bad_manifest_one_line_per_problem_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a.csv").write_text("time_s,OP,PV\n0,50,1\n")
    (tmp_path / "m.csv").write_text(
        "loop,path,loop-type,dt,colour\n"
        "A,a.csv,flow,,\n"
        "A,a.csv,steam,,\n"
        "B,nothing/*.csv,,-1,\n"
        "C d,a.csv,,,,extra\n"
    )
    out = tmp_path / "res"
    code = main(["fleet", "loop-check", str(tmp_path / "m.csv"), "--out", str(out)])
    *err, last = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert not out.exists()  # nothing ran
    expected = [
        (":1:", "'colour'", "unknown column"),
        (":3:", "'loop'", "duplicate loop name"),
        (":3:", "'loop-type'", "expected one of flow"),
        (":4:", "'path'", "no file matches the glob"),
        (":4:", "'dt'", "positive"),
        (":5:", "''", "more cells than columns"),
        (":5:", "'loop'", "letters, digits"),
    ]
    assert len(err) == len(expected), err
    for (line, col, what), got in zip(expected, err, strict=True):
        assert str(tmp_path / "m.csv") + line in got and col in got and what in got, got
    assert "7 problems in 4 lines" in last and "Traceback" not in last


def test_a_glob_of_several_files_is_a_manifest_problem(tmp_path: Path) -> None:
    for n in ("a1", "a2"):
        (tmp_path / f"{n}.csv").write_text("time_s,OP,PV\n0,50,1\n")
    (tmp_path / "m.csv").write_text("loop,path\nA,a*.csv\n")
    with pytest.raises(ManifestError) as err:
        read_loop_manifest(tmp_path / "m.csv")
    (q,) = err.value.problems
    assert (q.line, q.column) == (2, "path") and "matches 2 files" in q.message


def test_a_broken_file_fails_alone(
    plant: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "broken.csv").write_text("time_s,OP,PV\n0,50,1\n1,abc,2\n2,51,3\n")
    good = _files(plant)["FIC-ST1"]
    (tmp_path / "m.csv").write_text(f"loop,path\nGOOD,{good}\nBAD,broken.csv\n")
    code = main(["fleet", "loop-check", str(tmp_path / "m.csv"), "--out", str(tmp_path / "r"),
                 "--workers", "1", "-q"])  # fmt: skip
    cap = capsys.readouterr()
    assert code == 1
    table = pd.read_parquet(loops_path(tmp_path / "r")).set_index("loop")
    assert table.loc["GOOD", "state"] == "done" and table.loc["GOOD", "stiction"] == "stiction"
    assert table.loc["BAD", "state"] == "failed"
    assert "broken.csv" in table.loc["BAD", "reason"]
    assert "failed: BAD: " in cap.err and "Traceback" not in cap.err


def test_a_users_loops_table_is_never_replaced(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("time_s,OP,PV\n0,50,1\n")
    (tmp_path / "m.csv").write_text("loop,path\nA,a.csv\n")
    res = tmp_path / "res"
    res.mkdir()
    loops_path(res).write_bytes(b"mine")
    with pytest.raises(DataError, match="not written by fleet loop-check"):
        fleet_loop_check(read_loop_manifest(tmp_path / "m.csv"), res, workers=1)
    assert loops_path(res).read_bytes() == b"mine"
    loops_path(res).unlink()
    (res / "loop-traces").mkdir()  # nor a folder of traces
    with pytest.raises(DataError, match="loop-traces: exists and was not written"):
        fleet_loop_check(read_loop_manifest(tmp_path / "m.csv"), res, workers=1)


def test_report_renders_the_loops(plant: dict[str, Path], tmp_path: Path) -> None:
    page = tmp_path / "plant.html"
    assert main(["fleet", "report", str(plant["res"]), "--out", str(page)]) == 0
    text = page.read_text()
    assert '<table class="loops">' in text and "table.loops th" in text
    for name in _files(plant):
        assert f">{name}<" in text
    assert text.count(">stiction</span>") == 2
    png = tmp_path / "plant.png"
    valves, loops = write_report(plant["res"], png)
    assert valves == [] and set(loops) == set(_files(plant))
    assert set(loops[:2]) == {"FIC-ST1", "FIC-ST2"}  # the most probably sticking first
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["fleet", "report", str(plant["res"]), "--out", str(png)]) == 2  # no --force


def test_report_without_results_names_both_commands(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="fleet detect' or 'valvewatch fleet loop-check"):
        write_report(tmp_path, tmp_path / "p.html")
    assert not (tmp_path / "p.html").exists()


def test_the_loops_follow_the_valves_on_one_page(plant: dict[str, Path]) -> None:
    from valvewatch.fleet import SUMMARY_COLUMNS, loop_order, loop_png, loop_section, plant_html

    loops = pd.read_parquet(loops_path(plant["res"]))
    section = loop_section(loops, loop_png(loop_order(loops)))
    valves = pd.DataFrame({c: pd.Series(dtype="object") for c in SUMMARY_COLUMNS})
    page = plant_html(valves, b"", extra=section)
    assert page.index('<table class="valves">') < page.index('<table class="loops">')
    # each table sorts by its own columns: one script per table
    assert page.count('querySelectorAll("table.valves th")') == 1
    assert page.count('querySelectorAll("table.loops th")') == 1
    assert page.rstrip().endswith("</html>")
