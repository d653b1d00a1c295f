"""The HTML plant report: one self-contained page, every text escaped, valves in plant order."""

from __future__ import annotations

import base64
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.fleet import NE107, SUMMARY_COLUMNS, plant_html, simulate_fleet
from valvewatch.fleet._html import NE107_COLOURS

PNG = b"\x89PNG\r\n\x1a\n" + b"not really a picture"


class _Page(HTMLParser):
    """The parts of a page the tests look at: tags, sources, table rows, text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[str] = []
        self.sources: list[str] = []
        self.links: list[str] = []
        self.rows: list[list[str]] = []
        self.sort_keys: list[list[str | None]] = []
        self._cell: list[str] | None = None
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.tags.append(tag)
        if tag in ("img", "script") and a.get("src"):
            self.sources.append(str(a["src"]))
        if tag == "link" and a.get("href"):
            self.links.append(str(a["href"]))
        if tag == "tr":
            self.rows.append([])
            self.sort_keys.append([])
        if tag in ("td", "th"):
            self._cell = []
            self.sort_keys[-1].append(a.get("data-sort"))

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data: str) -> None:
        self.text.append(data)
        if self._cell is not None:
            self._cell.append(data)


def _parse(page: str) -> _Page:
    p = _Page()
    p.feed(page)
    p.close()
    return p


def _summary(rows: list[dict]) -> pd.DataFrame:
    base = dict.fromkeys(SUMMARY_COLUMNS)
    return pd.DataFrame([{**base, **r} for r in rows], columns=list(SUMMARY_COLUMNS))


def _valve(name: str, alarm: float | None, ratio: float, status: str) -> dict:
    return {
        "valve": name, "state": "done", "windows": 500, "faulty": 40,
        "faulty_fraction": 0.08, "first_fault_time_s": alarm, "alarm_time_s": alarm,
        "ratio_trend_per_day": 0.25, "max_ratio": ratio, "status": status,
        "status_code": int(NE107.from_label(status)),
    }  # fmt: skip


def test_every_text_is_escaped_and_the_page_is_self_contained():
    summary = _summary(
        [
            _valve("<b>x</b>", 3600.0, 9.0, "Maintenance required"),
            _valve("V&2", None, 0.5, "Good"),
            {"valve": "V3", "state": "failed", "reason": "<script>alert(1)</script> bad file"},
        ]
    )
    page = plant_html(summary, PNG, title="unit <7>")
    assert "<b>x</b>" not in page and "&lt;b&gt;x&lt;/b&gt;" in page
    assert "<script>alert" not in page
    p = _parse(page)
    assert "b" not in p.tags  # no markup came from the data
    assert p.tags.count("script") == 1  # the page's own sorting script only
    assert p.links == [] and len(p.sources) == 1
    assert p.sources[0].startswith("data:image/png;base64,")
    assert base64.b64decode(p.sources[0].split(",", 1)[1]) == PNG
    assert "unit <7>" in "".join(p.text)  # the title, escaped, reads back as given
    head, *body = p.rows
    assert head[:2] == ["rank", "valve"] and head[-1] == "NE 107 status"
    assert [r[1] for r in body] == ["<b>x</b>", "V&2", "V3"]  # alarm first, failed last
    assert body[0][0] == "1" and body[0][-1] == "Maintenance required (4)"
    assert body[1][-1] == "Good (0)" and body[1][5] == "-"  # no alarm
    assert body[2][2] == "failed: <script>alert(1)</script> bad file"
    assert body[0][3] == "8.0" and body[0][8] == "+0.25"
    assert p.sort_keys[1][5] == "3600.0" and p.sort_keys[2][5] == ""


def test_the_table_shows_each_valve_s_diagnosis_and_the_fault_s_fitted_onset():
    v = _valve("V1", 3600.0, 9.0, "Maintenance required")
    v.update(
        diagnosis_fault="pressure_offset", diagnosis_size=-4.03, diagnosis_unit="kPa",
        diagnosis_onset_time_s=3200.0, diagnosis_note="offset <b>low</b> (probability 0.90)",
    )  # fmt: skip
    w = _valve("V2", None, 0.5, "Good")
    w.update(diagnosis_fault="unknown")
    page = plant_html(_summary([v, w, _valve("V3", None, 0.4, "Good")]), PNG)
    assert "<b>low</b>" not in page and "offset &lt;b&gt;low&lt;/b&gt;" in page  # the tooltip
    p = _parse(page)
    head, *body = p.rows
    onset, diag = head.index("fault began (estimate)"), head.index("diagnosis")
    assert [r[diag] for r in body] == ["input pressure offset -4.03 kPa", "unknown fault", "-"]
    assert [r[onset] for r in body] == ["3200 s", "-", "-"]
    assert p.sort_keys[1][onset] == "3200.0"


def test_a_summary_written_before_the_diagnosis_columns_still_renders():
    old = [c for c in SUMMARY_COLUMNS if c not in ("diagnosis_onset_time_s",
           "diagnosis_onset_time", "diagnosis_note")]  # fmt: skip
    summary = _summary([_valve("V1", 3600.0, 9.0, "Maintenance required")])[old]
    head, *body = _parse(plant_html(summary, PNG)).rows
    assert body[0][head.index("fault began (estimate)")] == "-"


def test_each_ne107_status_has_its_colour_and_its_name():
    assert set(NE107_COLOURS) == {s.label for s in NE107}
    rows = [_valve(f"V{i}", 10.0 * i, 2.0, s.label) for i, s in enumerate(NE107)]
    page = plant_html(_summary(rows), PNG)
    for status, (back, _) in NE107_COLOURS.items():
        assert f"background:{back}" in page
        assert f"{status} ({int(NE107.from_label(status))})" in "".join(_parse(page).text)


@pytest.fixture(scope="module")
def small_plant(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("plant")
    simulate_fleet(
        3, root, days=0.1, dt=1.0, manifest_options={"sigmoids": "2", "starts": "1"}, rng=7
    )
    m = str(root / "manifest.csv")
    assert main(["-q", "fleet", "train", m, "--out", str(root / "models")]) == 0
    code = main(
        [
            "-q",
            "fleet",
            "detect",
            m,
            "--models",
            str(root / "models"),
            "--out",
            str(root / "results"),
        ]
    )
    assert code in (0, 1)
    return root


@pytest.mark.slow
def test_cli_writes_html_or_png_by_the_suffix(small_plant: Path, tmp_path: Path, capsys):
    results = str(small_plant / "results")
    out = tmp_path / "plant.html"
    assert main(["fleet", "report", results, "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    p = _parse(out.read_text(encoding="utf-8"))
    png = base64.b64decode(p.sources[0].split(",", 1)[1])
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    summary = pd.read_parquet(small_plant / "results" / "summary.parquet")
    body = p.rows[1:]
    assert sorted(r[1] for r in body) == sorted(summary["valve"])
    windows = {r[1]: int(r[2]) for r in body}
    assert windows == dict(zip(summary["valve"], summary["windows"].astype(int), strict=True))
    assert [out.name] == [f.name for f in tmp_path.iterdir()]  # no temporary left behind
    png_out = tmp_path / "plant.png"
    assert main(["fleet", "report", results, "--out", str(png_out)]) == 0
    assert png_out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert np.isfinite(summary["windows"].astype(float)).all()
