"""The constants the dashboard's scripts share with the server come from the server."""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

from valvewatch.live import PRECEDENCE
from valvewatch.ne107 import NE107
from valvewatch.web import MAX_POINTS
from valvewatch.web._pages import JOURNAL_COLUMNS, SPANS, SYMBOLS, error_page, page_constants

STATIC = Path(__file__).resolve().parents[2] / "src" / "valvewatch" / "web" / "static"


def _constants(page: str) -> dict:
    found = re.search(r'<body [^>]*data-constants="([^"]*)"', page)
    assert found, "the page hands no constants to its scripts"
    return json.loads(html.unescape(found.group(1)))


def test_every_page_hands_the_scripts_the_servers_constants():
    c = _constants(error_page(404, "Not found", "no such page"))
    assert c == json.loads(json.dumps(page_constants()))
    assert c["symbols"] == {**SYMBOLS, "none": "\u2013"}
    assert set(c["symbols"]) == {s.key for s in NE107} | {"none"}
    assert sorted(c["severity"], key=c["severity"].get) == [s.key for s in PRECEDENCE] + ["none"]
    assert c["spans"] == SPANS and c["spans"]["1d"] == 86400
    assert c["max_points"] == MAX_POINTS and c["journal"] == list(JOURNAL_COLUMNS)


def test_the_scripts_define_none_of_them_again():
    text = {p.name: p.read_text(encoding="utf-8") for p in STATIC.glob("*.js")}
    for name, js in text.items():
        assert "maintenance_required:" not in js, name  # a symbol or severity table
        assert re.search(r"SPANS = \{", js) is None, name
        assert re.search(r"Math\.min\(\d", js) is None, name  # a typed cap on points
        assert '"from_state", "to_state"' not in js, name
    assert "JSON.parse(body.dataset.constants)" in text["common.js"]
