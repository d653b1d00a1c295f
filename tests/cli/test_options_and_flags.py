"""The data options reach read_dataset as one ReadOptions; library messages say CLI flags."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pandas as pd
import pytest

from valvewatch._errors import DataError, ParameterError
from valvewatch.cli import build_parser, main
from valvewatch.cli._common import flag_message, flag_of, read_options
from valvewatch.data import ReadOptions, read_dataset


@pytest.mark.parametrize(
    ("message", "params", "expected"),
    [
        (
            "f.csv: column 'x' has 1 values outside 0..1 (first at line 3: 2); use "
            "output_range=(LO, HI) to declare its range",
            ("output_range",),
            "f.csv: column 'x' has 1 values outside 0..1 (first at line 3: 2); use "
            "--output-range LO,HI to declare its range",
        ),
        (
            "f.csv: no time column 'time_s'; name it with time_col or give the sample time with dt",
            ("time_col", "dt"),
            "f.csv: no time column 'time_s'; name it with --time-col or give the sample time "
            "with --dt",
        ),
        ("end=2 must be after start=5", ("end", "start"), "--end 2 must be after --start 5"),
        (
            "The 'n_sigmoids' parameter of NarxPredictor must be >= 0. Got -1 instead.",
            ("n_sigmoids",),
            "--sigmoids must be >= 0. Got -1 instead.",
        ),
        # a column named like a parameter is quoted, and left alone
        (
            "f.csv: no column 'input_col' for input_col",
            ("input_col",),
            "f.csv: no column 'input_col' for --input-col",
        ),
        # a plain word is a flag only where the error says it is a parameter
        ("the window of 160 samples", (), "the window of 160 samples"),
        ("(use delimiter=...)", (), "(use --delimiter ...)"),
    ],
)
def test_library_messages_are_said_with_the_commands_flags(message, params, expected):
    assert flag_message(DataError(message, params=params)) == expected


def test_every_read_option_is_a_flag_of_the_commands_that_read_records():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    for command in ("train", "predict", "detect", "inspect"):
        dests = {a.dest for a in sub[command]._actions}
        for f in fields(ReadOptions):
            assert f.name in dests, (command, f.name)
            assert flag_of(f.name) in sub[command]._option_string_actions, (command, f.name)
        # and their defaults are the library's
        argv = {"train": ["a", "--out", "m.json"], "predict": ["m", "a", "--out", "p.csv"],
                "detect": ["m", "a"], "inspect": ["a"]}[command]  # fmt: skip
        assert read_options(sub[command].parse_args(argv)) == ReadOptions()


def test_simulate_input_reads_no_output_column(tmp_path):
    parser = build_parser()
    args = parser.parse_args(["simulate", "--out", "x.csv", "--input", "in.csv", "--dt", "0.5"])
    opts = read_options(args)
    assert opts.output_col is None and opts.dt == 0.5


def test_read_options_are_checked_once_and_name_the_parameter():
    with pytest.raises(ParameterError, match="'layout' parameter of ReadOptions") as exc:
        ReadOptions(layout="diagonal")
    assert exc.value.params == ("layout",)
    with pytest.raises(ParameterError, match="'dt' parameter"):
        ReadOptions(dt=-1.0)
    with pytest.raises(ParameterError, match="end=1 must be after start=2"):
        ReadOptions(start=2.0, end=1.0)
    with pytest.raises(ParameterError, match="'input_range'"):
        ReadOptions(input_range=(1.0, 1.0))
    assert ReadOptions(missing_values=["Bad"]).missing_values == ("Bad",)
    with pytest.raises(TypeError, match="unknown read option"):
        read_dataset("x.csv", input_column="CV")


def test_options_and_keywords_give_the_same_record(tmp_path):
    f = tmp_path / "r.csv"
    pd.DataFrame({"t": np.arange(40.0), "CV %": np.linspace(10, 90, 40),
                  "X %": np.linspace(5, 95, 40)}).to_csv(f, index=False)  # fmt: skip
    opts = ReadOptions(input_col="CV %", output_col="X %", time_col="t", start=10.0, end=30.0)
    a = read_dataset(f, opts)
    b = read_dataset(f, input_col="CV %", output_col="X %", time_col="t", start=10.0, end=30.0)
    c = read_dataset(f, ReadOptions(input_col="CV %", output_col="X %", time_col="t"), end=30.0,
                     start=10.0)  # fmt: skip
    for ds in (b, c):
        np.testing.assert_array_equal(ds.u, a.u)
        np.testing.assert_array_equal(ds.y, a.y)
    assert a.n_samples == 20 and a.time_s[0] == 10.0
    np.testing.assert_allclose(a.u, np.linspace(10, 90, 40)[10:30] / 100)


@pytest.mark.slow
def test_train_and_predict_accept_dt_for_a_file_without_time(tmp_path, capsys):
    sim = tmp_path / "sim.csv"
    assert main(["-q", "simulate", "--out", str(sim), "--samples", "1600", "--seed", "4"]) == 0
    bare = tmp_path / "bare.csv"
    pd.read_csv(sim).drop(columns="time_s").to_csv(bare, index=False)
    model = tmp_path / "m.json"
    argv = ["-q", "train", str(bare), "--out", str(model), "--sigmoids", "0", "--starts", "1"]
    assert main(argv) == 2
    assert "--time-col or give the sample time with --dt" in capsys.readouterr().err
    assert main([*argv, "--dt", "0.1"]) == 0
    capsys.readouterr()
    pred = tmp_path / "p.csv"
    assert main(["-q", "predict", str(model), str(bare), "--out", str(pred), "--dt", "0.1"]) == 0
    out = pd.read_csv(pred)
    assert len(out) == 1600 and np.isfinite(out["predicted"].to_numpy()[5:]).all()
    # the time axis the --dt gives is the one of the file with time stamps
    with_time = read_dataset(sim)
    np.testing.assert_allclose(read_dataset(bare, dt=0.1).time_s, with_time.time_s)


def test_a_parameter_error_is_said_with_the_option_its_parsers_give():
    from valvewatch.cli._flags import command_flags

    parser = build_parser(lazy=True)
    args = parser.parse_args(["train", "x.csv", "--out", "m.json"])
    flags = command_flags(parser, args)
    assert flags["n_sigmoids"] == "--sigmoids" and flags["rng"] == "--seed"
    assert flags["dt"] == "--dt" and flags["n_du"] == "--n-du"
    e = ParameterError(parameter="n_sigmoids", expected="an integer 0..200", given=-1, owner="X")
    assert flag_message(e, flags) == "--sigmoids must be an integer 0..200. Got -1 instead."
    other = ParameterError(parameter="y_init", expected="a scalar", given=[1, 2])
    assert flag_message(other, flags) == str(other)  # no option sets it: the library's words


def test_a_bad_option_value_from_the_library_names_the_option(tmp_path, capsys):
    out = tmp_path / "x.csv"
    assert main(["simulate", "--out", str(out), "--samples", "20", "--adc-bits", "40"]) == 2
    err = capsys.readouterr().err
    assert "error: --adc-bits must be an integer 1..32. Got 40 instead." in err
    assert not out.exists()
