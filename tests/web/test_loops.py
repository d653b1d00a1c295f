"""The dashboard over fleet results with loops (``fleet loop-check``): the fleet page's
list of loops, a loop's page, its trace endpoint, and what a source without loops says."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest
from markupsafe import escape

pytest.importorskip("starlette", reason="the web extra is not installed")

from valvewatch.cli import main
from valvewatch.fleet import loop_order, loop_trace_path, loops_path, read_loop_trace
from valvewatch.web import create_app

from .servers import local_client


@pytest.fixture
def results(loop_results, tmp_path):
    """A copy of the session's loop results, free to change."""
    return shutil.copytree(loop_results, tmp_path / "results")


@pytest.fixture
def client(results):
    return local_client(create_app(results))


def _table(results) -> pd.DataFrame:
    return pd.read_parquet(loops_path(results))


def _esc(text: str) -> str:
    """``text`` as the pages' templates escape it."""
    return str(escape(text))


def _plain(x):
    return None if x is None or x is pd.NA or (isinstance(x, float) and np.isnan(x)) else x


def test_the_fleet_page_lists_the_loops_in_the_order_and_with_the_values_of_loops_parquet(
    client, results
):
    frame = _table(results)
    done = loop_order(frame)["loop"].tolist()
    failed = sorted(frame.loc[frame["state"] == "failed", "loop"])
    assert done[:2] != ["FIC-OK1"] and failed == ["BROKEN"]  # the healthy loop is not first
    listed = client.get("/api/loops").json()["loops"]
    assert [r["loop"] for r in listed] == done + failed
    by = frame.set_index("loop")
    for r in listed:
        row = by.loc[r["loop"]]
        for col in ("stiction", "probability", "size_pct", "slip_jump_pct", "size_low_pct",
                    "size_high_pct", "period_s", "oscillation", "loop_type", "tag",
                    "state"):  # fmt: skip
            assert r[col] == _plain(row[col]), (r["loop"], col)
    page = client.get("/")
    assert page.status_code == 200 and 'data-loops="1"' in page.text
    assert re.findall(r'<tr data-loop="([^"]+)">', page.text) == done + failed
    for r in listed:
        cells = page.text.split(f'<tr data-loop="{r["loop"]}">')[1].split("</tr>")[0]
        assert f'<a href="/loops/{r["loop"]}">' in cells
        if r["state"] != "done":
            assert "failed" in cells and f'title="{_esc(r["reason"])}"' in cells
            continue
        assert f"verdict-{r['stiction'].replace(' ', '-')}" in cells
        assert f"{r['probability']:.2f}" in cells
        if r["stiction"] == "stiction":
            size = f"{r['size_pct']:.2f} <small>({r['size_low_pct']:.2f}..{r['size_high_pct']:.2f})"
            assert size in cells and f"{r['slip_jump_pct']:.2f}" in cells
        if r["oscillation"]:
            assert f"<td>{r['period_s']:.0f} s</td>" in cells
        else:  # a period read from an irregular oscillation is not shown as one
            assert "<td>none regular</td>" in cells
    assert '<div id="valves" hidden>' in page.text  # loops only: no valve tiles shown


def test_a_loop_page_shows_the_rows_verdict_evidence_and_health(client, results):
    by = _table(results).set_index("loop")
    for name in ("FIC-ST1", "LIC-ST1", "FIC-OK1"):
        row = by.loc[name]
        one = client.get(f"/api/loops/{name}").json()
        assert one["methods"] == json.loads(row["methods"])
        assert one["stiction"] == row["stiction"] and one["probability"] == row["probability"]
        assert one["travel_pct"] == row["travel_pct"] and one["reversals"] == row["reversals"]
        page = client.get(f"/loops/{name}")
        assert page.status_code == 200 and "loop.js" in page.text and "chart.js" in page.text
        assert f'data-loop="{name}"' in page.text and f"<title>Loop {name} " in page.text
        text = page.text
        assert (
            f"<strong>{row['stiction']}</strong>, probability <strong>{row['probability']:.2f}"
            in text
        )
        assert _esc(row["stiction_reason"]) in text
        methods = re.findall(r'<tr data-method="([^"]+)"><th>[^<]*</th><td>([^<]*)</td>', text)
        assert methods == [(m["name"], m["verdict"]) for m in one["methods"]]
        for m in one["methods"]:
            assert _esc(m["reason"]) in text
        assert f"{row['travel_pct']:.1f} % of span" in text
        assert f"<td>{row['reversals']}</td>" in text
        assert f"{row['samples']} samples at {row['dt_s']:g} s" in text
        name_shown = f'title="{_esc(row["file"])}"><span class="key">record</span> {name}.csv<'
        assert name_shown in text
        osc = text.split('<tr data-fact="oscillation">')[1].split("</tr>")[0]
        if row["oscillation"]:
            n = row["oscillation_periods"]
            said = f"{row['period_s']:.0f} s, regularity {row['regularity']:.2f}, {n} periods read"
            assert said in osc
        else:
            assert "none regular" in osc and "period" not in osc
        for chart in ("chart-op", "chart-pv", "chart-op-pv"):
            assert f'id="{chart}"' in text
    assert "level&#39;s rate of change against OP" in client.get("/loops/LIC-ST1").text


def test_the_trace_is_the_stored_trace_and_the_op_pv_plot_the_judged_stretch(client, results):
    for name in ("FIC-ST1", "LIC-ST1"):
        row = _table(results).set_index("loop").loc[name]
        tr = read_loop_trace(results, name).frame
        d = client.get(f"/api/loops/{name}/trace?points=5000").json()
        assert d["stored"] is True and d["unix"] is False and d["decimated"] is False
        assert d["t"] == tr["time_s"].tolist() and d["samples"] == len(tr)
        for k in ("op", "pv", "sp"):
            assert d[k]["min"] == d[k]["max"] == tr[k].tolist()
        judged = tr[(tr["sample"] >= row["judged_start"]) & (tr["sample"] < row["judged_stop"])]
        assert d["judged"] == [judged["time_s"].iloc[0], judged["time_s"].iloc[-1]]
        y = "pv_rate" if name.startswith("LIC") else "pv"
        c = d["op_pv"]
        assert c["y_signal"] == y and c["samples"] == int(np.isfinite(judged[y]).sum())
        assert c["x_range"][0] == judged["op"].min() and c["x_range"][1] == judged["op"].max()
        assert c["y_range"][0] == judged[y].min()
        few = client.get(f"/api/loops/{name}/trace?points=40").json()
        assert few["decimated"] is True and few["points"] <= 40 and sum(few["count"]) == len(tr)
        assert max(few["op"]["max"]) == tr["op"].max() and min(few["pv"]["min"]) == tr["pv"].min()


def test_a_missing_loop_is_404_and_a_bad_name_400(client):
    for url in ("/loops/NOPE", "/api/loops/NOPE", "/api/loops/NOPE/trace"):
        r = client.get(url)
        said = r.json()["error"] if "/api/" in url else r.text
        expected = "no loop 'NOPE'" if "/api/" in url else _esc("no loop 'NOPE'")
        assert r.status_code == 404 and expected in said, url
    bad = client.get("/loops/%3Cscript%3Ealert(1)")
    assert bad.status_code == 400 and "<script>alert" not in bad.text
    assert "&lt;script&gt;alert(1)" in bad.text
    r = client.get("/api/loops/FIC-ST1/trace?points=0")
    assert r.status_code == 400 and "'points'" in r.json()["error"]
    assert client.get("/api/loops/FIC-ST1/trace?since=1").status_code == 400


def test_a_failed_loop_and_a_loop_without_a_trace_say_why(client, results):
    page = client.get("/loops/BROKEN")
    assert page.status_code == 200 and "Not checked" in page.text and "broken.csv" in page.text
    assert client.get("/api/loops/BROKEN/trace").json()["note"].startswith("no trace stored")
    loop_trace_path(results, "FIC-OK1").unlink()  # results of an older fleet loop-check
    d = client.get("/api/loops/FIC-OK1/trace").json()
    assert d["stored"] is False and d["t"] == [] and d["op_pv"] is None
    assert "run 'valvewatch fleet loop-check' again" in d["note"]


def test_a_hostile_tag_is_shown_as_text(results):
    frame = _table(results)
    hostile = '<script>alert(1)</script><img src=x onerror="alert(2)">'
    frame.loc[frame["loop"] == "FIC-ST1", "tag"] = hostile
    frame.to_parquet(loops_path(results), index=False)
    client = local_client(create_app(results))
    for url in ("/", "/loops/FIC-ST1"):
        text = client.get(url).text
        assert hostile not in text and "<img src=x" not in text and "<script>alert" not in text
        assert _esc(hostile) in text, url
    assert client.get("/api/loops/FIC-ST1").json()["tag"] == hostile


def test_a_new_loop_check_run_changes_the_version_the_pages_follow(results):
    from valvewatch.web._fleet_source import FleetResultsReader

    reader = FleetResultsReader(results)
    before = reader.version()
    frame = _table(results)
    frame.loc[frame["loop"] == "FIC-OK1", "probability"] = 0.999
    frame.to_parquet(results / ".new.parquet", index=False)
    (results / ".new.parquet").replace(loops_path(results))  # as fleet loop-check writes it
    assert reader.version() != before
    assert reader.loops()[0]["loop"] == "FIC-OK1"


def test_a_source_without_loops_shows_no_loop_section(fleet_results, store):
    for source, caps in ((fleet_results, 'data-loops="1"'), (store, 'data-loops="0"')):
        client = local_client(create_app(source))
        page = client.get("/")
        assert page.status_code == 200 and caps in page.text
        assert 'id="loops"' not in page.text and "Loops:" not in page.text
        assert '<div id="valves">' in page.text
        assert client.get("/api/loops").json() == {"loops": []}
        r = client.get("/loops/V001")
        assert r.status_code == 404 and _esc("no loop 'V001'") in r.text


def _serve_error(path, capsys):
    assert main(["serve", str(path), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


def test_a_damaged_loop_table_is_one_line_exit_2(results, capsys):
    table = loops_path(results)
    good = table.read_bytes()
    table.write_bytes(good[: len(good) // 2])
    assert f"{table}: not a readable loop table" in _serve_error(results, capsys)
    frame = pd.read_parquet(pd.io.common.BytesIO(good))
    frame.drop(columns=["probability"]).to_parquet(table)
    assert "no column 'probability'" in _serve_error(results, capsys)
    bad = frame.copy()
    bad.loc[0, "loop"] = "../x"
    bad.to_parquet(table)
    assert "column 'loop' has a bad loop name '../x'" in _serve_error(results, capsys)
    pd.concat([frame, frame.iloc[:1]]).to_parquet(table)
    assert "lists 'FIC-ST1' twice" in _serve_error(results, capsys)


def test_valves_and_loops_in_one_folder_share_the_fleet_page(fleet_results, loop_results, tmp_path):
    both = shutil.copytree(fleet_results, tmp_path / "both")
    for part in ("loops.parquet", "loop-traces", "loop-signals", "receipts/loops"):
        src = loop_results / part
        copy = shutil.copytree if src.is_dir() else shutil.copy
        copy(src, both / part)
    client = local_client(create_app(both))
    page = client.get("/").text
    assert '<div id="valves">' in page and 'id="loops"' in page  # the tiles, then the loops
    assert [v["valve"] for v in client.get("/api/valves").json()["valves"]] == [
        "V001",
        "V002",
        "V003",
    ]
    assert len(client.get("/api/loops").json()["loops"]) == 4
    assert client.get("/valves/V003").status_code == client.get("/loops/FIC-ST1").status_code == 200
