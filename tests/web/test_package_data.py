"""Every file the pages load is package data, so a non-editable install serves it."""

from __future__ import annotations

import fnmatch
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "src" / "valvewatch" / "web" / "static"


def test_static_files_are_package_data_and_referenced_files_exist():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["valvewatch.web"]
    files = sorted(p.name for p in STATIC.iterdir())
    assert files and all(
        any(fnmatch.fnmatch(f"static/{f}", pat) for pat in patterns) for f in files
    )
    pages = (ROOT / "src" / "valvewatch" / "web" / "_pages.py").read_text()
    named = set(re.findall(r'"([a-z]+\.(?:js|css))"', pages)) | {"common.js", "dashboard.css"}
    assert named <= set(files)
