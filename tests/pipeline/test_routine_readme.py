"""The README's open-loop sequence gives the numbers it gave before ``detect`` used the
model file's ``routine`` section; only keys and lines are added.

``data/readme_valve.json`` is what ``valvewatch train healthy.csv --out valve.json`` wrote
for the README's healthy record at the commit before the section existed (no ``routine``
key); ``data/readme_valve_routine.json`` is what ``train`` wrote for the same record at
the commit that added the section (the same network and rule, plus ``routine``).
``data/readme_detect.txt``, ``.json`` and ``.csv`` are what ``valvewatch detect valve.json
sticky.csv`` printed (the table, ``--json``) and wrote (``--csv``) for the README's sticky
record before ``detect`` read the section; it printed the same for both model files.
(Since then ``detect`` adds the recommended action: a last ``action:`` line, and the
summary's ``diagnosis_condition`` and ``diagnosis_action``; nothing else changed.)

A file without the section must be detected to the byte as before. A file with it gets
the routine-data verdicts: every key of the old ``--json`` keeps its value (the windows'
energies, scores, ``faulty`` and verdicts, the summary's counts), and the table keeps
every old line in order.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from valvewatch.cli import main

DATA = Path(__file__).parent / "data"


@pytest.fixture
def sticky(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]):
    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "--out", "sticky.csv", "--samples", "3000", "--noise-std", "0.002",
            "--friction", "0.10", "--seed", "2"]  # fmt: skip
    assert main(argv) == 0
    capsys.readouterr()
    return tmp_path


def _model(folder: Path, fixture: str) -> None:
    shutil.copy(DATA / fixture, folder / "valve.json")  # the name the outputs print


def _out(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 0
    return capsys.readouterr().out


def _want(name: str) -> str:
    return (DATA / name).read_text(encoding="utf-8")


def test_the_fixtures_are_a_file_without_and_one_with_the_section() -> None:
    old = json.loads(_want("readme_valve.json"))
    new = json.loads(_want("readme_valve_routine.json"))
    assert "routine" not in old and new["routine"]["kind"] == "routine"
    same = set(old) - {"training"}  # the training's timings differ
    assert set(new) - set(old) == {"routine"}
    assert all(old[k] == new[k] for k in same)


def test_without_the_section_the_table_is_the_one_printed_before(sticky, capsys) -> None:
    _model(sticky, "readme_valve.json")
    assert _out(capsys, ["detect", "valve.json", "sticky.csv"]) == _want("readme_detect.txt")


def test_without_the_section_the_json_is_the_one_printed_before(sticky, capsys) -> None:
    _model(sticky, "readme_valve.json")
    got = _out(capsys, ["detect", "valve.json", "sticky.csv", "--json"])
    assert got == _want("readme_detect.json")


def test_without_the_section_the_windows_table_is_the_one_written_before(sticky, capsys) -> None:
    _model(sticky, "readme_valve.json")
    _out(capsys, ["detect", "valve.json", "sticky.csv", "--csv", "w.csv"])
    assert (sticky / "w.csv").read_bytes() == (DATA / "readme_detect.csv").read_bytes()


def _added(old: Any, new: Any, path: str = "$") -> list[str]:
    """The paths ``new`` adds to ``old``; fails on any old value changed or missing."""
    if isinstance(old, dict):
        assert isinstance(new, dict), path
        missing = set(old) - set(new)
        assert not missing, f"{path}: {sorted(missing)} missing"
        out = [f"{path}.{k}" for k in new if k not in old]
        for k in old:
            out += _added(old[k], new[k], f"{path}.{k}")
        return out
    if isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), path
        pairs = enumerate(zip(old, new, strict=True))
        return [p for i, (a, b) in pairs for p in _added(a, b, f"{path}[{i}]")]
    assert new == old, f"{path}: {new!r}, was {old!r}"
    return []


def test_with_the_section_the_json_only_adds_the_routine_summary(sticky, capsys) -> None:
    _model(sticky, "readme_valve_routine.json")
    new = json.loads(_out(capsys, ["detect", "valve.json", "sticky.csv", "--json"]))
    old = json.loads(_want("readme_detect.json"))
    assert _added(old, new) == ["$.summary.routine"]
    routine = new["summary"]["routine"]
    assert routine["not_judged"] == 0 and routine["verdicts"]["faulty"] == len(new["windows"])


def test_with_the_section_the_table_keeps_every_old_line(sticky, capsys) -> None:
    _model(sticky, "readme_valve_routine.json")
    new = _out(capsys, ["detect", "valve.json", "sticky.csv"]).splitlines()
    old = _want("readme_detect.txt").splitlines()
    it = iter(new)
    assert all(line in it for line in old), "an old line changed or moved"
    added = [line for line in new if line not in old]
    heads = ("verdicts: ", "not judged: 0 of 18 windows", "judged windows that could show, ")
    assert len(added) == len(heads)
    assert all(a.startswith(h) for a, h in zip(added, heads, strict=True))


def test_with_the_section_the_windows_table_is_the_one_written_before(sticky, capsys) -> None:
    _model(sticky, "readme_valve_routine.json")
    _out(capsys, ["detect", "valve.json", "sticky.csv", "--csv", "w.csv"])
    assert (sticky / "w.csv").read_bytes() == (DATA / "readme_detect.csv").read_bytes()
