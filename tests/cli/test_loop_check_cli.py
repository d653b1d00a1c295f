"""`valvewatch loop-check` through main([...]): the JSON, the text, the figure, the errors."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.loops import SimulatedCase, simulated_case


@pytest.fixture(scope="module")
def sticky_csv(tmp_path_factory):
    rec = simulated_case(SimulatedCase("flow", "stiction", 4.0, 2.0, "choudhury", 11))
    f = tmp_path_factory.mktemp("loops") / "FIC101.csv"
    pd.DataFrame({"time_s": rec.time_s, "FIC101.SP": rec.sp, "FIC101.PV": rec.pv,
                  "FIC101.OP": rec.op, "FIC101.MODE": "AUTO"}).to_csv(f, index=False)  # fmt: skip
    return f


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_the_json_object_of_the_contract(sticky_csv, capsys):
    d = _json(capsys, ["loop-check", str(sticky_csv), "--json"])
    assert d["stiction"]["verdict"] == "stiction"
    assert d["stiction"]["size_pct"] == pytest.approx(4.0, abs=1.0)
    lo, hi = d["stiction"]["interval_pct"]
    assert lo <= d["stiction"]["size_pct"] <= hi
    assert d["oscillation"]["present"] is True and d["oscillation"]["period_s"] > 0
    assert {"travel_pct", "reversals", "time_at_limits_s"} <= set(d["valve"])
    assert d["samples"] == 1500 and d["dt_s"] == 1.0
    assert d["tag"] == "FIC101" and d["loop_type"] == "flow"
    assert [m["name"] for m in d["stiction"]["methods"]] == [
        "horch", "he_curve_fit", "bicoherence", "hammerstein"]  # fmt: skip


def test_the_text_names_the_verdict_and_each_method(sticky_csv, capsys):
    assert main(["loop-check", str(sticky_csv)]) == 0
    out = capsys.readouterr().out
    assert "stiction: stiction, probability" in out
    for name in ("horch:", "he_curve_fit:", "bicoherence:", "hammerstein:", "valve: travel"):
        assert name in out


@pytest.mark.slow
def test_a_simulator_file_is_read_without_options(tmp_path, capsys):
    f = tmp_path / "loop.csv"
    assert main(["-q", "simulate", "--loop", "--out", str(f), "--duration", "600",
                 "--loop-type", "flow", "--record-every", "1", "--seed", "2"]) == 0  # fmt: skip
    capsys.readouterr()
    d = _json(capsys, ["loop-check", str(f), "--json", "--loop-type", "flow"])
    assert d["samples"] == 600 and d["loop_type"] == "flow" and d["loop_type_source"] == "given"
    assert d["stiction"]["verdict"] in ("no stiction", "cannot tell")


def test_several_files_give_one_object_with_every_loop(sticky_csv, tmp_path, capsys):
    d = _json(capsys, ["loop-check", str(sticky_csv), str(sticky_csv), "--json"])
    assert len(d["loops"]) == 2
    assert d["loops"][0]["oscillation"]["source"] == "shared"


def test_the_figure_is_written_and_not_replaced_unasked(sticky_csv, tmp_path, capsys):
    fig = tmp_path / "loop.png"
    assert main(["-q", "loop-check", str(sticky_csv), "--plot", str(fig)]) == 0
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert main(["loop-check", str(sticky_csv), "--plot", str(fig)]) == 2
    err = capsys.readouterr().err.strip()
    assert "already exists" in err and "--force" in err and len(err.splitlines()) == 1
    assert main(["-q", "loop-check", str(sticky_csv), "--plot", str(fig), "--force"]) == 0
    assert main(["loop-check", str(sticky_csv), str(sticky_csv), "--plot", str(fig)]) == 2
    assert "--plot takes one FILE" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("text", "args", "match"),
    [
        ("time_s,valve,flow\n0,1,2\n10,2,3\n", [], "--op-col"),
        ("time_s,op,pv\n0,1,2\n10,x,3\n", [], "line 3, column 'op'"),
        ("time_s,op,pv\n0,1,2\n10,2,3\n", ["--op-col", "nope"], "--op-col"),
        ("time_s,op,pv\n0,150,2\n10,2,3\n", ["--op-range", "0,100"], "--op-range"),
        ("", [], "empty"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, text, args, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    assert main(["loop-check", str(f), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert match in err and str(f) in err


def test_a_missing_file_and_a_bad_option(tmp_path, capsys):
    assert main(["loop-check", str(tmp_path / "none.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["loop-check", str(tmp_path / "none.csv"), "--loop-type", "steam"]) == 2
    assert "--loop-type" in capsys.readouterr().err


def test_a_plant_export_reads_without_options(stiction, capsys):
    f = next((stiction / "stiction_data").glob("*FIC46005_0902*"))
    d = _json(capsys, ["loop-check", str(f), "--json"])
    assert d["tag"] == "2111FIC46005" and d["loop_type"] == "flow"
    assert d["stiction"]["verdict"] == "stiction" and d["oscillation"]["present"]
