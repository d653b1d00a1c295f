"""One settings type for training: the CLI's flags, the manifest's empty cells and the
library take the same defaults, and the command lines say the library's names."""

from __future__ import annotations

import argparse
import dataclasses
import inspect
from pathlib import Path

import pytest

from valvewatch.cli import build_parser
from valvewatch.fleet import read_manifest
from valvewatch.pipeline import TrainingSettings, detect_record

#: Settings that ``train`` has no flag for: ``window`` is the detector's (fixed at 160
#: for calibration), ``physical`` is always on from the command line, ``train_start``
#: and ``train_end`` bound a fleet valve's span (the command takes ``--start``/``--end``
#: of the data options instead), ``extra_input_lags`` is the estimator's ``extra_nb``.
NOT_FLAGS = {"window", "physical", "train_start", "train_end", "extra_input_lags"}


def _subparser(name: str) -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


def _dests(p: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {a.dest: a for a in p._actions if a.option_strings}


def test_every_training_setting_is_a_train_flag_of_the_same_name() -> None:
    flags = _dests(_subparser("train"))
    for name in set(TrainingSettings.names()) - NOT_FLAGS:
        assert name in flags, name
        assert flags[name].option_strings[0] == "--" + name.replace("_", "-"), name


def test_train_flags_default_to_the_settings_defaults() -> None:
    args = build_parser().parse_args(["train", "x.csv", "--out", "m.json"])
    settings = TrainingSettings.from_values(vars(args))
    assert settings == TrainingSettings()
    default = TrainingSettings()
    for f in dataclasses.fields(TrainingSettings):
        if f.name in vars(args) and f.name not in NOT_FLAGS:
            value = getattr(args, f.name)
            if value is None:  # an optional flag left out: the setting keeps its default
                continue
            assert (tuple(value) if isinstance(value, list) else value) == getattr(
                default, f.name
            ), f.name


def test_empty_manifest_cells_take_the_same_defaults(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("time_s,pressure_kpa,position\n0,20,0.1\n0.1,30,0.2\n")
    cols = ["na", "nb", "nk", "n-du", "sigmoids", "average", "starts", "seed",
            "false-alarm-rate", "calibration", "references", "val-fraction"]  # fmt: skip
    (tmp_path / "m.csv").write_text(
        "valve,path," + ",".join(cols) + "\nV1,a.csv," + "," * (len(cols) - 1) + "\n"
    )
    row = read_manifest(tmp_path / "m.csv").valves[0]
    assert row.train == TrainingSettings()
    assert (row.train.na, row.train.n_du, row.train.average) == ("auto", "auto", 8)


def test_a_manifest_cell_of_auto_is_the_flag_of_auto(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("time_s,pressure_kpa,position\n0,20,0.1\n0.1,30,0.2\n")
    (tmp_path / "m.csv").write_text("valve,path,na,nb,nk\nV1,a.csv,auto,2,0\n")
    row = read_manifest(tmp_path / "m.csv").valves[0]
    args = build_parser().parse_args(
        ["train", "x.csv", "--out", "m.json", "--na", "auto", "--nb", "2", "--nk", "0"]
    )
    assert row.train == TrainingSettings.from_values(vars(args))


@pytest.mark.parametrize("bad", ["x", "-1", "1.5"])
def test_a_bad_order_cell_is_named(tmp_path: Path, bad: str) -> None:
    from valvewatch.fleet import ManifestError

    (tmp_path / "a.csv").write_text("time_s,pressure_kpa,position\n0,20,0.1\n0.1,30,0.2\n")
    (tmp_path / "m.csv").write_text(f"valve,path,nb\nV1,a.csv,{bad}\n")
    with pytest.raises(ManifestError) as info:
        read_manifest(tmp_path / "m.csv")
    assert [(q.line, q.column) for q in info.value.problems] == [(2, "nb")]


def test_detect_flags_are_the_library_names() -> None:
    """What ``detect`` sets from the command line, ``detect_record`` takes by name."""
    flags = set(_dests(_subparser("detect")))
    params = set(inspect.signature(detect_record).parameters) - {"valve", "rec", "names"}
    library_only = {"rule", "extra", "on_time_axis", "routine", "signals"}  # set by --rule/
    # --threshold/--rule-file, --extra-input-col, the fleet's tables, the stored rule's
    # being used, and --plot (the per-sample traces are kept for the figure only)
    assert params - library_only <= flags
    assert {"rule", "threshold", "rule_file", "extra_input_col"} <= flags
