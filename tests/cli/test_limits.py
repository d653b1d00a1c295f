"""Impossible requests are refused up front with one line; memory stays bounded by the data.

The limits are patched down so that small files and counts reach them: no test makes a
large file or allocates a large array.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from valvewatch import _limits
from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import simulate


def _one_line(err: str, command: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"valvewatch {command}: error:"), err
    assert "Traceback" not in err
    return lines[0]


def test_simulate_a_billion_samples_is_refused_before_allocating(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["-q", "simulate", "--out", str(out), "--samples", "1000000000"]) == 2
    line = _one_line(capsys.readouterr().err, "simulate")
    assert "--samples: 1e+09 samples is more than the 20,000,000 samples a record may hold" in line
    assert not out.exists()


def test_the_sample_limit_is_exact(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 500)
    assert main(["-q", "simulate", "--out", str(tmp_path / "a.csv"), "--samples", "500"]) == 0
    assert main(["-q", "simulate", "--out", str(tmp_path / "b.csv"), "--samples", "501"]) == 2
    assert "more than the 500 samples" in _one_line(capsys.readouterr().err, "simulate")
    assert main(["-q", "reproduce", "fig5", "--samples", "501", "--out",
                 str(tmp_path / "f.png")]) == 2  # fmt: skip
    assert "--samples: 501 samples" in _one_line(capsys.readouterr().err, "reproduce")


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "table1", "--trials", "1000000"],
        ["reproduce", "table1", "--calibration-windows", "200000"],
        ["reproduce", "small-faults", "--healthy-windows", "100000"],
        ["reproduce", "fig3", "--signals", "100000"],
        ["reproduce", "table1", "--warmup", "20000000"],
        ["demo", "--trials", "100000"],
    ],
)
def test_experiments_too_large_for_memory_are_refused_first(tmp_path, capsys, argv):
    assert main(["-q", *argv, "--out", str(tmp_path / "x")]) == 2
    line = _one_line(capsys.readouterr().err, argv[0])
    assert "samples an experiment may hold in memory" in line and "at most" in line
    assert list(tmp_path.iterdir()) == []


def test_a_single_line_file_is_refused_without_reading_it_whole(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_limits, "MAX_LINE_BYTES", 100_000)
    f = tmp_path / "one-line.csv"
    f.write_text("time_s,pressure_kpa,position," + ",".join(["1.5"] * 60_000))  # 240 kB
    assert main(["-q", "inspect", str(f)]) == 2
    line = _one_line(capsys.readouterr().err, "inspect")
    assert f"{f}: line 1 is longer than 100,000 bytes" in line


def _wide_header(tmp_path, n_extra):
    """A record whose header has many extra columns: its first line is over 64 KiB."""
    names = ["time_s", "pressure_kpa", "position"] + [f"extra{i:05d}" for i in range(n_extra)]
    row = lambda k: ",".join([f"{0.1 * k:.1f}", "50", "0.5"] + ["0"] * n_extra)  # noqa: E731
    f = tmp_path / "wide.csv"
    f.write_text(",".join(names) + "\n" + "\n".join(row(k) for k in range(5)) + "\n")
    assert len(",".join(names)) > 65536
    return f


def test_a_first_line_beyond_the_sniffed_bytes_is_read(tmp_path, capsys, monkeypatch):
    f = _wide_header(tmp_path, 6000)
    assert main(["-q", "inspect", str(f)]) == 0
    assert "5 rows -> 5 samples" in capsys.readouterr().out
    monkeypatch.setattr(_limits, "MAX_FIELDS", 5000)
    assert main(["-q", "inspect", str(f)]) == 2
    line = _one_line(capsys.readouterr().err, "inspect")
    assert "line 1 has 6,003 comma-separated fields, more than the 5,000" in line


def test_a_sparse_tail_adds_samples_not_a_grid(tmp_path, capsys, monkeypatch):
    # 2000 samples at 0.1 s, then a tail of 50 samples an hour apart
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 5000)  # the old grid would be 1.8 million
    t = np.r_[np.arange(2000) * 0.1, 200.0 + 3600.0 * np.arange(1, 51)]
    g = np.random.default_rng(1)
    u = band_limited_uniform(t.size, rng=g)
    f = tmp_path / "tail.csv"
    pd.DataFrame({"time_s": t, "pressure_kpa": 20 + 80 * u, "position": simulate(u)}).to_csv(
        f, index=False
    )
    assert main(["-q", "inspect", str(f)]) == 0
    out = capsys.readouterr().out
    assert "2050 samples" in out and "segments: 51" in out


def test_sliding_windows_restarted_one_by_one_are_bounded(tmp_path, capsys, monkeypatch):
    g = np.random.default_rng(2)
    u = band_limited_uniform(1000, rng=g)
    f = tmp_path / "r.csv"
    pd.DataFrame({"time_s": np.arange(1000) * 0.1, "pressure_kpa": 20 + 80 * u,
                  "position": simulate(u)}).to_csv(f, index=False)  # fmt: skip
    from valvewatch.model import NarxPredictor

    m = NarxPredictor(n_sigmoids=0, n_starts=1, analysis=False, rng=0).fit(u, simulate(u))
    m.save(tmp_path / "m.json")
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 100_000)  # 841 windows x 160 = 134 560
    argv = ["-q", "detect", str(tmp_path / "m.json"), str(f), "--rule", "threshold",
            "--threshold", "1", "--restart", "window", "--step", "1"]  # fmt: skip
    assert main(argv) == 2
    line = _one_line(capsys.readouterr().err, "detect")
    assert "--restart window with --step: 1.346e+05 samples of window copies" in line
    assert main([*argv[:-1], "2"]) == 0  # 421 windows x 160 = 67 360 samples
