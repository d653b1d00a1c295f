"""Malformed data files through the command line: exit status 2, one line, file untouched."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io

from valvewatch.cli import main

GOOD = "time_s,pressure_kpa,position\n0,50,0.5\n0.1,60,0.6\n0.2,70,0.7\n"


def _parquet_bytes(tmp_path: Path) -> bytes:
    f = tmp_path / "full.parquet"
    pd.DataFrame({"time_s": np.arange(100.0), "pressure_kpa": 50.0, "position": 0.5}).to_parquet(f)
    return f.read_bytes()


def _mat_bytes(tmp_path: Path, **variables) -> bytes:
    f = tmp_path / "full.mat"
    scipy.io.savemat(f, variables or {"rec": np.vstack([np.arange(50.0), np.full(50, 50.0)])})
    return f.read_bytes()


def _hdf5_mat() -> bytes:
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5"
    return text.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02" + b"IM" + b"\x89HDF\r\n\x1a\n" * 8


# name: (file name, content (str, bytes, or a builder of tmp_path), extra argv, text expected)
CASES = {
    "empty file": ("a.csv", "", [], "the file is empty"),
    "only blank lines": ("a.csv", "\n\n  \n", [], "only blank lines"),
    "header only": ("a.csv", "time_s,pressure_kpa,position\n", [], "no data rows"),
    "binary garbage": (
        "a.csv",
        bytes(np.random.default_rng(5).integers(0, 256, 4000, dtype=np.uint8)),
        [],
        "not a text table",
    ),
    "NUL bytes": ("a.csv", b"time_s,pressure_kpa\x00\x00\x01,position\n0,1,2\n", [], "binary"),
    "truncated inside a quote": (
        "a.csv",
        'time_s,pressure_kpa,position\n0,50,0.5\n0.1,"6',
        [],
        "ends inside a quoted field",
    ),
    "truncated parquet": ("a.parquet", lambda d: _parquet_bytes(d)[:300], [], "Parquet"),
    "text named parquet": ("a.parquet", GOOD, [], "cannot be read as a Parquet file"),
    "truncated mat": ("a.mat", lambda d: _mat_bytes(d)[:150], ["--input-col", "1"], "MATLAB"),
    "garbage mat": ("a.mat", b"not a matlab file at all" * 10, [], "MATLAB"),
    "mat v7.3": ("a.mat", _hdf5_mat(), [], "v7.3"),
    "mat without the variable": (
        "a.mat",
        _mat_bytes,
        ["--mat-var", "OneHourTestData", "--input-col", "1", "--time-col", "0"],
        "no variable 'OneHourTestData'",
    ),
    "mat text variable": (
        "a.mat",
        lambda d: _mat_bytes(d, note=np.array(["hello"])),
        ["--mat-var", "note"],
        "not a real numeric matrix",
    ),
    "mat channel out of range": (
        "a.mat",
        _mat_bytes,
        ["--input-col", "7", "--time-col", "0"],
        "--input-col 7: the file has 2 columns",
    ),
    "wrong delimiter in the file": (
        "a.csv",
        GOOD.replace(",", "|"),
        [],
        "use --delimiter",
    ),
    "wrong delimiter given": ("a.csv", GOOD, ["--delimiter", ";"], "no column 'pressure_kpa'"),
    "missing column": ("a.csv", "time_s,other,position\n0,1,0.5\n1,2,0.5\n", [], "no column"),
    "duplicate column names": (
        "a.csv",
        "time_s,pressure_kpa,position,pressure_kpa\n0,50,0.5,51\n1,60,0.6,61\n",
        [],
        "appears 2 times in the header",
    ),
    "same column for input and output": (
        "a.csv",
        GOOD,
        ["--output-col", "pressure_kpa"],
        "both name column",
    ),
    "text in a numeric column": (
        "a.csv",
        GOOD + "0.3,abc,0.8\n",
        [],
        "line 5, column 'pressure_kpa': not a number ('abc')",
    ),
    "infinite value": ("a.csv", GOOD + "0.3,inf,0.8\n", [], "not finite"),
    "all-NaN column": (
        "a.csv",
        "time_s,pressure_kpa,position\n0,50,\n1,60,NaN\n2,70,Bad\n",
        [],
        "has no values",
    ),
    "row with too many fields": (
        "a.csv",
        GOOD + "0.3,80,0.8,9\n",
        [],
        "line 5 has 4 fields",
    ),
    "time going backwards": (
        "a.csv",
        GOOD + "0.1,80,0.8\n",
        [],
        "line 5, time column 'time_s': time is not increasing",
    ),
    "repeated stamps refused": (
        "a.csv",
        GOOD + "0.2,80,0.8\n",
        ["--duplicates", "error"],
        "repeats the previous row",
    ),
    "unreadable time stamp": (
        "a.csv",
        "time,pressure_kpa,position\n2024-01-01T00:00:00,50,0.5\nyesterday,60,0.5\n",
        [],
        "line 3, time column 'time': cannot read 'yesterday'",
    ),
    "time zone on some stamps only": (
        "a.csv",
        "time,pressure_kpa,position\n2024-01-01T00:00:00Z,50,0.5\n2024-01-01T00:00:01,60,0.5\n",
        [],
        "has no time zone",
    ),
    "values outside the declared range": (
        "a.csv",
        GOOD,
        ["--input-range", "0,60"],
        "outside 0..60 kPa beyond its 5 % tolerance, -3..63 (first at line 4: 70)",
    ),
    "output in percent without a range": (
        "a.csv",
        "time_s,pressure_kpa,position\n0,50,50\n1,60,60\n",
        [],
        "use --output-range",
    ),
    "no time column and no dt": (
        "a.csv",
        "pressure_kpa,position\n50,0.5\n60,0.6\n",
        [],
        "--dt",
    ),
    "named time column absent": ("a.csv", GOOD, ["--time-col", "stamp"], "no column 'stamp'"),
    "long table without the tag": (
        "a.csv",
        "tag,time,value\ncv,0,50\ncv,1,60\nx,0,0.5\nx,1,0.5\n",
        ["--input-col", "FIC1.OP", "--output-col", "x", "--time-col", "time"],
        "no tag 'FIC1.OP'",
    ),
    "long tags that never overlap in time": (
        "a.csv",
        "tag,time,value\ncv,0,50\ncv,1,60\nx,5,0.5\nx,6,0.5\n",
        ["--input-col", "cv", "--output-col", "x", "--time-col", "time"],
        "do not overlap in time",
    ),
    "unsupported extension": ("a.xlsx", GOOD, [], "unsupported file type '.xlsx'"),
}

USAGE_CASES = {
    "bad --input-range text": (["--input-range", "20-100"], "--input-range"),
    "equal --output-range": (["--output-range", "5,5"], "--output-range"),
    "negative --max-gap": (["--max-gap", "-1"], "--max-gap"),
    "bad --delimiter": (["--delimiter", "ab"], "--delimiter"),
    "unknown --layout": (["--layout", "diagonal"], "--layout"),
}


def _materialise(tmp_path: Path, content) -> bytes:
    if callable(content):
        content = content(tmp_path)
    return content.encode() if isinstance(content, str) else content


def _assert_one_line(err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_file_gives_status_2_one_line_and_is_not_touched(tmp_path, capsys, case):
    fname, content, extra, needle = CASES[case]
    data = _materialise(tmp_path, content)
    src = tmp_path / fname
    src.write_bytes(data)
    os.utime(src, (1_600_000_000, 1_600_000_000))
    code = main(["inspect", str(src), *extra])
    _assert_one_line(capsys.readouterr().err, str(src), needle)
    assert code == 2
    assert src.read_bytes() == data
    assert src.stat().st_mtime == 1_600_000_000


def test_at_least_25_malformed_inputs():
    assert len(CASES) + len(USAGE_CASES) + 3 >= 25


SIMULATE_CASES = (
    "binary garbage",
    "empty file",
    "header only",
    "mat v7.3",
    "missing column",
    "text in a numeric column",
    "time going backwards",
    "truncated parquet",
    "unsupported extension",
    "values outside the declared range",
)


@pytest.mark.parametrize("case", SIMULATE_CASES)
def test_simulate_input_reports_the_same_errors(tmp_path, capsys, case):
    fname, content, extra, needle = CASES[case]
    data = _materialise(tmp_path, content)
    src = tmp_path / fname
    src.write_bytes(data)
    out = tmp_path / "out.csv"
    code = main(["simulate", "--out", str(out), "--input", str(src), *extra])
    _assert_one_line(capsys.readouterr().err, str(src), needle)
    assert code == 2 and not out.exists() and src.read_bytes() == data


@pytest.mark.parametrize("case", sorted(USAGE_CASES))
def test_bad_option_text_gives_status_2_and_one_line(tmp_path, capsys, case):
    extra, needle = USAGE_CASES[case]
    src = tmp_path / "a.csv"
    src.write_text(GOOD)
    code = main(["inspect", str(src), *extra])
    _assert_one_line(capsys.readouterr().err, needle)
    assert code == 2


def test_folder_and_missing_path(tmp_path, capsys):
    assert main(["inspect", str(tmp_path)]) == 2
    _assert_one_line(capsys.readouterr().err, str(tmp_path), "is a folder")
    missing = tmp_path / "nope.csv"
    assert main(["inspect", str(missing)]) == 2
    _assert_one_line(capsys.readouterr().err, str(missing), "no such file")


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0,
    reason="root can read a file without read permission, so the case cannot be made",
)
def test_unreadable_file(tmp_path, capsys):
    src = tmp_path / "secret.csv"
    src.write_text(GOOD)
    src.chmod(0)
    try:
        assert main(["inspect", str(src)]) == 2
        _assert_one_line(capsys.readouterr().err, str(src), "permission denied")
    finally:
        src.chmod(0o644)


def test_inspect_prints_what_it_sees(tmp_path, capsys):
    src = tmp_path / "a.csv"
    src.write_text("time_s;CV [%];X [%]\n0;50,5;40\n1;Bad;41\n2;52;42\n10;53;43\n11;54;44\n")
    assert main(["-q", "inspect", str(src), "--input-col", "CV", "--output-col", "X"]) == 0
    out = capsys.readouterr().out
    assert "semicolon-separated, decimal ','" in out
    assert "missing cells: 1 (Bad 1)" in out
    assert "segments: 2" in out and "gaps at 2..10 s" in out
    assert main(["-q", "inspect", str(src), "--input-col", "1", "--output-col", "2", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["segments"] == [[0, 3], [3, 5]]
    assert s["status_counts"] == {"Bad": 1}
    assert s["input"]["engineering"]["min"] == 50.5
