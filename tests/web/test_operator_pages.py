"""What an operator reads: tags, signals lost over a fault, valid actions, the shift report."""

from __future__ import annotations

import re

import pytest

pytest.importorskip("starlette", reason="the web extra is not installed")

from valvewatch.cli import main
from valvewatch.web import create_app, position_ranges, read_tags, write_shift_report
from valvewatch.web._server import config_tags

from .servers import local_client

END = 1_797_336_000.0  # the sample stores' last window: 2026-12-15T12:00:00Z
SHIFT = ["--since", "2026-12-15T04:00", "--until", "2026-12-15T12:00"]

CONFIG = """\
[source]
endpoint = "opc.tcp://localhost:4840"
[store]
path = "store"
[[valve]]
name = "V002"
model = "v.json"
description = "Feed water control"
service = "boiler feed"
area = "Boiler house"
unit = "%"
position_range = [4.0, 20.0]
[[valve]]
name = "V003"
model = "v.json"
area = "Tank farm"
position_range = [5.0, 5.0]
"""


def _buttons(html: str) -> dict[str, bool]:
    """The valve page's action buttons: action -> shown (not ``hidden``)."""
    return {
        m.group(1): "hidden" not in m.group(2)
        for m in re.finditer(r'<button type="button" data-action="(\w+)"([^>]*)>', html)
    }


def test_a_lost_signal_is_said_with_its_time_and_the_fault_beneath(store):
    c = local_client(create_app(store))
    v2 = {v["valve"]: v for v in c.get("/api/valves").json()["valves"]}["V002"]
    assert v2["status_label"] == "Failure" and v2["signal"] == "signals lost"
    assert "signals lost" in v2["reasons"] and "signals stale" not in v2["reasons"]
    # the last sample came one window (160 s) before the last verdict
    assert v2["last_sample_unix"] == END - 160.0
    assert v2["beneath"]["status_label"] == "Maintenance required"
    assert v2["beneath"]["reasons"] == ["fault alarm unacknowledged"]


def test_the_last_window_says_its_residual_against_its_limit(store):
    c = local_client(create_app(store))
    w = {v["valve"]: v for v in c.get("/api/valves").json()["valves"]}["V003"]["last_window"]
    # the sample store's score is the residual energy of 160 samples at residual_rms_pct
    n = w["score"] / (w["residual_rms_pct"] / 100) ** 2
    assert n == pytest.approx(160.0)
    assert n * (w["residual_limit_pct"] / 100) ** 2 == pytest.approx(w["threshold"])
    assert w["verdict"] == "faulty"


def test_only_the_actions_an_alarm_allows_are_offered(store):
    c = local_client(create_app(store))
    unacked = _buttons(c.get("/valves/V003").text)
    assert unacked["ack"] and not unacked["unshelve"] and not unacked["unsuppress"]
    shelved = _buttons(c.get("/valves/V005").text)
    assert shelved["unshelve"] and not shelved["ack"]
    normal = _buttons(c.get("/valves/V001").text)
    assert not normal["ack"] and not normal["unshelve"]
    read_only = local_client(create_app(store, read_only=True))
    assert _buttons(read_only.get("/valves/V003").text) == {}


def test_tags_are_shown_escaped(store):
    tags = {"V003": {"description": "Feed <b>valve</b>", "area": "Boiler 1", "unit": "%"}}
    c = local_client(create_app(store, tags=tags))
    v3 = c.get("/api/valves/V003").json()
    assert v3["tags"] == tags["V003"]
    page = c.get("/valves/V003").text
    assert "Feed &lt;b&gt;valve&lt;/b&gt;" in page and "<b>valve</b>" not in page
    assert "Boiler 1" in page


def test_tags_and_ranges_come_from_a_configuration(tmp_path):
    cfg = tmp_path / "plant.toml"
    cfg.write_text(CONFIG)
    assert read_tags(cfg) == {
        "V002": {
            "description": "Feed water control",
            "service": "boiler feed",
            "area": "Boiler house",
            "unit": "%",
        },
        "V003": {"area": "Tank farm"},
    }
    assert position_ranges(cfg) == {"V002": (4.0, 20.0)}  # V003's range is no range
    tags, ranges = config_tags(cfg, {"V003": {"area": "North"}})
    assert tags["V003"] == {"area": "North"} and tags["V002"]["unit"] == "%"
    assert ranges == {"V002": (4.0, 20.0)}


def test_tags_come_from_a_manifest_and_bad_ones_name_the_row(tmp_path):
    good = tmp_path / "plant.csv"
    good.write_text("valve,record,description,area\nV001,a.csv,Steam inlet,Turbine hall\n")
    assert read_tags(good) == {"V001": {"description": "Steam inlet", "area": "Turbine hall"}}
    twice = tmp_path / "twice.csv"
    twice.write_text("valve,description\nV001,a\nV001,b\n")
    with pytest.raises(Exception, match=r"twice\.csv: row 3: valve 'V001' listed twice"):
        read_tags(twice)
    long = tmp_path / "long.toml"
    long.write_text(f'[[valve]]\nname = "V001"\ndescription = "{"x" * 201}"\n')
    with pytest.raises(Exception, match=r"long\.toml: valve 'V001': 'description'"):
        read_tags(long)


def test_the_report_page_lists_the_shift(store):
    c = local_client(create_app(store))
    r = c.get("/report?since=2026-12-15T04:00&until=2026-12-15T12:00")
    assert r.status_code == 200
    assert "12 valves" in r.text
    status = r.text.split('id="report-status"')[1].split("</table>")[0]
    assert "Failure" in status and "Maintenance required" in status
    signals = r.text.split('id="report-signals"')[1].split("</table>")[0]
    assert "V002" in signals and "signals lost" in signals
    assert c.get("/report?since=2026-12-15T12:00&until=2026-12-15T04:00").status_code == 400


def test_the_shift_report_file_stands_alone(store, tmp_path):
    out = tmp_path / "shift.html"
    r = write_shift_report(store, out, since=END - 8 * 3600, until=END, now=END)
    html = out.read_text()
    assert "<script" not in html and "<style" in html and 'href="/' not in html
    assert r["counts"]["valves"] == "12 valves"
    assert [s["valve"] for s in r["signals"]] == ["V002"]
    assert {f["valve"] for f in r["faults"]} >= {"V002", "V003"}


def test_the_shift_report_command(store, tmp_path, capsys):
    out = tmp_path / "shift.html"
    assert main(["serve", str(store), "--shift-report", str(out), *SHIFT]) == 0
    assert "written to" in capsys.readouterr().err and out.stat().st_size > 0
    out.write_text("the user's file")
    assert main(["serve", str(store), "--shift-report", str(out), *SHIFT]) == 2
    err = capsys.readouterr().err
    assert "already exists" in err and len(err.strip().splitlines()) == 1
    assert out.read_text() == "the user's file"
    assert main(["serve", str(store), "--shift-report", str(out), "--force", *SHIFT]) == 0
    assert "Shift report" in out.read_text()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--since", "8h"], "go with --shift-report"),
        (["--shift-report", "{out}", "--since", "soon"], "--since/--until"),
        (["--shift-report", "{out}", "--since", "99999999999999"], "years 1..9999"),
        (["--shift-report", "{out}", "--until", "0001-01-01T00:00:00+14:00"], "years 1..9999"),
        (["--shift-report", "{out}", "--timezone", "Mars/Olympus"], "--timezone"),
        (["--timezone", "Mars/Olympus"], "--timezone"),
        (["--tags", "{tags}"], "tags come from"),
    ],
)
def test_bad_report_options_are_one_line(store, tmp_path, capsys, args, words):
    (tmp_path / "tags.txt").write_text("V001")
    fill = {"out": str(tmp_path / "r.html"), "tags": str(tmp_path / "tags.txt")}
    assert main(["serve", str(store), *(a.format(**fill) for a in args)]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1
    assert not (tmp_path / "r.html").exists()


def test_a_fleet_results_directory_has_no_shift_report(fleet_results, tmp_path, capsys):
    out = tmp_path / "r.html"
    assert main(["serve", str(fleet_results), "--shift-report", str(out)]) == 2
    assert "fleet report" in capsys.readouterr().err and not out.exists()
