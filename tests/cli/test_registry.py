"""The command registry: every listed command is defined by its module, and only when used."""

from __future__ import annotations

import argparse
import importlib

import pytest

from valvewatch.cli import COMMANDS, build_parser, main

from ..helpers import modules_after


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.name)
def test_each_module_defines_its_command_with_the_listed_summary(command):
    sub = argparse.ArgumentParser().add_subparsers()
    importlib.import_module(f"valvewatch.cli.{command.module}").add_parser(sub)
    listed = {a.dest: a.help for a in sub._choices_actions}
    assert listed == {command.name: command.summary}


def test_names_are_unique_and_the_parser_lists_them_in_order():
    names = [c.name for c in COMMANDS]
    assert len(set(names)) == len(names)
    for lazy in (True, False):
        sub = next(a for a in build_parser(lazy=lazy)._actions if a.dest == "command")
        assert [a.dest for a in sub._choices_actions] == names
        assert [a.help for a in sub._choices_actions] == [c.summary for c in COMMANDS]


def test_the_lazy_parser_parses_as_the_full_one():
    argv = ["detect", "m.json", "r.csv", "--window", "100", "-q"]
    lazy = build_parser(lazy=True).parse_args(argv)
    full = build_parser().parse_args(argv)
    assert vars(lazy).keys() == vars(full).keys()
    assert {k: v for k, v in vars(lazy).items() if k != "func"} == {
        k: v for k, v in vars(full).items() if k != "func"
    }
    assert lazy.window == 100 and lazy.quiet is True


def test_top_level_help_imports_no_command_module():
    mods = modules_after(
        "import contextlib, io\nfrom valvewatch.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    main(['--help'])"
    )
    commands = {f"valvewatch.cli.{c.module}" for c in COMMANDS}
    assert "valvewatch.cli" in mods
    assert mods & commands == set()
    assert mods & {"numpy", "importlib.metadata"} == set()


def test_running_a_command_imports_its_module_only(capsys):
    assert main(["model-info", "--help"]) == 0
    assert capsys.readouterr().out.startswith("usage: valvewatch model-info")
    mods = modules_after(
        "import contextlib, io\nfrom valvewatch.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    main(['inspect', '--help'])"
    )
    loaded = {c.module for c in COMMANDS if f"valvewatch.cli.{c.module}" in mods}
    assert loaded == {"_inspect"}
