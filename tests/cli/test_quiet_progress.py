"""Quiet progress and one vocabulary: one line per step by default, details with ``-v``,
counts in the singular when there is one, NE 107's own names."""

from __future__ import annotations

import argparse
import logging
import re
from pathlib import Path

import pytest

from valvewatch._words import plural
from valvewatch.cli import main
from valvewatch.cli._output import progress

CLI = Path(__file__).resolve().parents[2] / "src" / "valvewatch" / "cli"
LIVE_DEMO = CLI.parent / "live" / "_live_demo.py"


@pytest.fixture(scope="module")
def record(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("progress") / "healthy.csv"
    rc = main(["-q", "simulate", "--out", str(p), "--samples", "1600", "--seed", "1",
               "--noise-std", "0.002"])  # fmt: skip
    assert rc == 0
    return p


def _train(record: Path, out: Path, *flags: str) -> None:
    argv = [*flags, "train", str(record), "--out", str(out), "--sigmoid-grid", "0,4",
            "--starts", "2", "--seed", "0"]  # fmt: skip
    assert main(argv) == 0


@pytest.mark.slow
def test_train_prints_a_few_step_lines_by_default_and_details_with_v(
    record, tmp_path, capsys
) -> None:
    _train(record, tmp_path / "a.json")
    quiet = capsys.readouterr().err.splitlines()
    # about 70 lines before: every order candidate, every N, every final fit
    assert 2 <= len(quiet) <= 8, quiet
    assert any(ln.startswith("training on ") for ln in quiet)
    assert any(ln.startswith("fitting the predictor") for ln in quiet)
    assert not any(ln.startswith(" ") for ln in quiet), quiet
    _train(record, tmp_path / "b.json", "-v")
    loud = capsys.readouterr().err.splitlines()
    assert len(loud) > len(quiet) + 10
    assert any(ln.startswith("  N =  4") for ln in loud)
    assert any(ln.startswith("  final fit ") for ln in loud)


@pytest.mark.slow
def test_train_after_the_command_name_takes_v_too(record, tmp_path, capsys) -> None:
    argv = ["train", str(record), "--out", str(tmp_path / "c.json"), "--sigmoid-grid", "0,4",
            "--starts", "1", "-v"]  # fmt: skip
    assert main(argv) == 0
    assert "  final fit " in capsys.readouterr().err


def test_progress_prints_steps_details_only_with_verbose_nothing_when_quiet(capsys) -> None:
    for quiet, verbose, want in (
        (False, False, "step\n"),
        (False, True, "step\n  detail\n"),
        (True, True, ""),
    ):
        args = argparse.Namespace(quiet=quiet, verbose=verbose)
        progress(args, "step")
        progress(args, "  detail")
        assert capsys.readouterr().err == want


def test_plural() -> None:
    assert [plural(n, "alarm") for n in (0, 1, 2)] == ["0 alarms", "1 alarm", "2 alarms"]
    assert plural(1, "day") == "1 day" and plural(7, "day") == "7 days"


#: A count printed before a fixed plural noun: ``f"{n} valves"``, ``f"{len(x)} files"``.
_FIXED_PLURAL = re.compile(
    r"\{(?:len\([^{}]*\)|[a-z_.]+)\} (?:alarms|days|valves|files|segments|trials|members)\b"
)


@pytest.mark.parametrize("path", sorted(CLI.glob("*.py")), ids=lambda p: p.name)
def test_no_command_prints_a_count_with_a_fixed_plural_or_an_s_in_brackets(path) -> None:
    text = path.read_text(encoding="utf-8")
    assert not re.findall(r"\}[ a-z]*\(s\)", text), "use plural(n, noun)"
    assert not _FIXED_PLURAL.findall(text), "use plural(n, noun)"


def test_ne107_is_printed_by_its_own_names_only() -> None:
    """The member names (MAINTENANCE_REQUIRED) and store keys are not printed: the labels."""
    for path in [*CLI.glob("*.py"), LIVE_DEMO]:
        text = path.read_text(encoding="utf-8")
        assert not re.search(r"NE107\([^()]*\)\.name\b", text), path.name
        assert not re.search(r"\bst(atus)?\.name\b", text), path.name


@pytest.mark.parametrize(
    ("valves", "want"), [(1, "no alarms: 1 valve normal"), (2, "no alarms: all 2 valves normal")]
)
def test_alarms_of_a_store_without_alarms_counts_its_valves(tmp_path, capsys, valves, want):
    from valvewatch.live import Store

    store = tmp_path / "store"
    with Store(store, create=True) as s:
        for k in range(valves):
            with s.transaction(f"V00{k + 1}"):
                pass
    assert main(["alarms", str(store)]) == 0
    assert capsys.readouterr().out.strip() == want


@pytest.mark.slow
def test_reproduce_diagnosis_reports_each_valve_and_with_v_each_trial(capsys, caplog) -> None:
    caplog.set_level(logging.INFO)  # as the command line sets it
    assert main(["reproduce", "diagnosis", "--trials", "1", "--segment", "160"]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "diagnosing 1 trial of 11 cases on each of 5 valves ..."
    assert [ln.split(" (")[0] for ln in lines[1:]] == [f"valve {j} of 5" for j in range(1, 6)]
    assert not [r for r in caplog.records if r.name.startswith("valvewatch.diagnosis")]
    assert main(["-v", "reproduce", "diagnosis", "--trials", "1", "--segment", "160"]) == 0
    loud = capsys.readouterr().err.splitlines()
    assert sum(ln.startswith("  trial 1 of 1 done") for ln in loud) == 5
    said = [r.getMessage() for r in caplog.records if r.name.startswith("valvewatch.diagnosis")]
    assert sum(m.startswith("diagnosis over 160 samples") for m in said) == 55
