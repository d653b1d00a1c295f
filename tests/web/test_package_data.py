"""Every file the pages load is package data, so a non-editable install serves it."""

from __future__ import annotations

import fnmatch
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
WEB = ROOT / "src" / "valvewatch" / "web"
STATIC = WEB / "static"


def test_static_files_are_package_data_and_referenced_files_exist():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["valvewatch.web"]
    files = sorted(p.name for p in STATIC.iterdir())
    templates = sorted(f"templates/{p.name}" for p in (WEB / "templates").iterdir())
    shipped = [f"static/{f}" for f in files] + templates
    assert files and templates
    assert all(any(fnmatch.fnmatch(f, pat) for pat in patterns) for f in shipped)
    pages = (ROOT / "src" / "valvewatch" / "web" / "_pages.py").read_text()
    named = set(re.findall(r'"([a-z]+\.(?:js|css))"', pages)) | {"common.js", "dashboard.css"}
    assert named <= set(files)
    from valvewatch.web._pages import PAGES

    # every page has its template, every template but the shared ones is a page
    assert {f"templates/{p.key}.html" for p in PAGES} | {
        "templates/base.html",
        "templates/error.html",
        "templates/macros.html",
    } == set(templates)
