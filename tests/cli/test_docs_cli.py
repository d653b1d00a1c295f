"""``valvewatch docs`` and the pages the ``--help`` texts name: installed with the package."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from valvewatch.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted(p.stem for p in (ROOT / "docs").glob("*.md"))


def _helps(parser: argparse.ArgumentParser) -> list[str]:
    """The help text of ``parser`` and of every subcommand under it."""
    out = [parser.format_help()]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                out.extend(_helps(child))
    return out


def test_docs_lists_every_page_with_its_title(capsys) -> None:
    assert len(PAGES) >= 10
    assert main(["docs"]) == 0
    out = capsys.readouterr().out
    listed = [ln.split()[0] for ln in out.splitlines()[: len(PAGES)]]
    assert listed == PAGES
    assert "Live monitoring over OPC UA" in out


@pytest.mark.parametrize("name", ["monitoring", "monitoring.md", "docs/monitoring.md"])
def test_docs_prints_a_page(name, capsys) -> None:
    assert main(["docs", name]) == 0
    assert capsys.readouterr().out == (ROOT / "docs" / "monitoring.md").read_text("utf-8")


def test_an_unknown_page_is_one_line_naming_the_pages(capsys) -> None:
    assert main(["docs", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'nope'" in err and "monitoring" in err


def test_every_help_names_pages_that_valvewatch_docs_prints() -> None:
    texts = _helps(build_parser())
    named = {m for t in texts for m in re.findall(r"valvewatch docs ([a-z-]+)", t)}
    assert {"monitoring", "fleet", "diagnosis"} <= named
    assert named <= set(PAGES), named - set(PAGES)
    for t in texts:  # a path into the source tree, which an installed package lacks
        assert not re.search(r"docs/[a-z-]+\.md", t), t


@pytest.mark.slow
def test_the_wheel_carries_the_pages_and_docs_reads_them_from_it(tmp_path) -> None:
    """Build the wheel as ``pip install .`` does and run ``docs`` from its contents."""
    pytest.importorskip("setuptools", minversion="77")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
         "-q", "-w", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    (wheel,) = tmp_path.glob("valvewatch-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        z.extractall(tmp_path / "site")
    assert {f"valvewatch/docs/{p}.md" for p in PAGES} <= names
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    run = subprocess.run(
        [sys.executable, "-m", "valvewatch", "docs", "monitoring", "--path"],
        capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    page = Path(run.stdout.strip())
    assert page == tmp_path / "site" / "valvewatch" / "docs" / "monitoring.md"
    assert page.read_text("utf-8") == (ROOT / "docs" / "monitoring.md").read_text("utf-8")
