"""Every command has a working --help, and usage errors are one line with status 2."""

from __future__ import annotations

import pytest

from valvewatch.cli import build_parser, main


def _commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sorted(sub.choices)


def test_the_contract_commands_exist():
    assert {"simulate", "train", "predict", "detect", "reproduce", "demo"} <= set(_commands())


@pytest.mark.parametrize("command", _commands())
def test_help_of_every_command(command, capsys):
    assert main([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: valvewatch {command}")
    assert "%%" not in out  # argparse escapes must not leak into the text


def test_top_level_help_and_version(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for command in _commands():
        assert command in out
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("valvewatch ")


@pytest.mark.parametrize("argv", [[], ["nonsense"], ["simulate", "--no-such-option"]])
def test_usage_errors_are_one_line(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "error" in err
    assert "error: valvewatch" not in err  # the program is named once


@pytest.mark.parametrize("where", ["before", "after"])
def test_quiet_before_or_after_the_command(where, tmp_path, capsys):
    out = tmp_path / "sim.csv"
    args = ["simulate", "--out", str(out), "--samples", "50"]
    argv = ["-q", *args] if where == "before" else [*args, "-q"]
    assert main(argv) == 0
    assert out.is_file()
    assert capsys.readouterr().err == ""
    assert main(["simulate", "--out", str(out), "--samples", "50"]) == 2  # exists: refused
    assert "already exists" in capsys.readouterr().err
    assert main(["simulate", "--out", str(tmp_path / "b.csv"), "--samples", "50"]) == 0
    assert capsys.readouterr().err != ""  # progress without -q
