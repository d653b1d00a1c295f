"""`valvewatch simulate` through main([...])."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate


def test_simulate_writes_the_paper_valve(tmp_path, capsys):
    out = tmp_path / "v.csv"
    assert main(["simulate", "--out", str(out), "--samples", "500", "--seed", "3"]) == 0
    df = pd.read_csv(out)
    assert list(df.columns) == ["time_s", "pressure_kpa", "position"]
    assert len(df) == 500
    np.testing.assert_allclose(np.diff(df.time_s), 0.1)
    u = (df.pressure_kpa.to_numpy() - 20) / 80
    np.testing.assert_allclose(df.position, simulate(u), atol=1e-9)
    assert "wrote" in capsys.readouterr().out


def test_simulate_is_reproducible_and_seeded(tmp_path):
    a, b, c = (tmp_path / n for n in ("a.csv", "b.csv", "c.csv"))
    main(["simulate", "--out", str(a), "--samples", "300", "--seed", "1", "--noise-std", "0.01"])
    main(["simulate", "--out", str(b), "--samples", "300", "--seed", "1", "--noise-std", "0.01"])
    main(["simulate", "--out", str(c), "--samples", "300", "--seed", "2", "--noise-std", "0.01"])
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


def test_simulate_with_fault_and_parameters(tmp_path):
    out = tmp_path / "f.parquet"
    args = [
        "simulate",
        "--out",
        str(out),
        "--samples",
        "400",
        "--seed",
        "4",
        "--stroke-time",
        "3",
        "--time-constant",
        "0.5",
        "--friction",
        "0.04",
        "--pressure-offset-kpa",
        "-5",
        "--fault-start",
        "100",
        "--fault-ramp",
        "50",
        "--dt",
        "0.2",
    ]
    assert main(args) == 0
    df = pd.read_parquet(out)
    u = (df.pressure_kpa.to_numpy() - 20) / 80
    p = ValveParams(stroke_time_s=3, time_constant_s=0.5, friction=0.04)
    expected = simulate(u, p, dt=0.2, faults=[FaultSpec("pressure_offset", -5.0, 100, 50)])
    np.testing.assert_allclose(df.position, expected, atol=1e-12)
    np.testing.assert_allclose(np.diff(df.time_s), 0.2)


def test_simulate_driven_by_a_file_input(tmp_path):
    src = tmp_path / "plant.csv"
    cv = 100 * band_limited_uniform(200, rng=9)
    pd.DataFrame({"t": np.arange(200) * 0.5, "CV %": cv}).to_csv(src, index=False)
    before = src.read_bytes()
    out = tmp_path / "replay.csv"
    code = main(
        [
            "simulate",
            "--out",
            str(out),
            "--input",
            str(src),
            "--input-col",
            "CV %",
            "--input-range",
            "0,100",
            "--time-col",
            "t",
        ]
    )
    assert code == 0
    df = pd.read_csv(out)
    np.testing.assert_allclose(df.pressure_kpa, 20 + 0.8 * cv, atol=1e-6)
    np.testing.assert_allclose(df.position, simulate(cv / 100, dt=0.5), atol=1e-9)
    np.testing.assert_allclose(np.diff(df.time_s), 0.5)
    assert src.read_bytes() == before


def _write(tmp_path, text, name="in.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


BAD_FILES = {
    "missing column": ("time_s,other\n0,1\n0.1,2\n", "no column 'pressure_kpa'"),
    "non-numeric cell": ("time_s,pressure_kpa\n0,50\n0.1,abc\n", "not a number ('abc')"),
    "NaN": ("time_s,pressure_kpa\n0,\n0.1,NaN\n0.2,\n", "no values"),
    "time not increasing": ("time_s,pressure_kpa\n0,50\n0.2,50\n0.1,50\n", "not increasing"),
    "outside range": ("time_s,pressure_kpa\n0,50\n0.1,150\n", "outside 20..100"),
    "empty file": ("", "empty"),
    "header only": ("time_s,pressure_kpa\n", "no data rows"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_input_files_give_one_line_and_status_2(tmp_path, capsys, case):
    text, needle = BAD_FILES[case]
    src = _write(tmp_path, text)
    out = tmp_path / "out.csv"
    code = main(["simulate", "--out", str(out), "--input", str(src)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert str(src) in err and needle in err
    assert "Traceback" not in err
    assert not out.exists()
    assert src.read_text() == text


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--samples", "0"], "--samples"),
        (["--samples", "many"], "--samples"),
        (["--friction", "1.5"], "--friction"),
        (["--dt", "-0.1"], "--dt"),
        (["--excitation", "chirp"], "--excitation"),
        (["--input-range", "20"], "--input-range"),
        (["--noise-std", "nan"], "--noise-std"),
        (["--min-hold", "40"], "--min-hold"),
        (["--bogus"], "--bogus"),
    ],
)
def test_bad_options_give_one_line_and_status_2(tmp_path, capsys, argv, needle):
    code = main(["simulate", "--out", str(tmp_path / "o.csv"), *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert needle in err


def test_missing_out_is_a_usage_error(capsys):
    assert main(["simulate"]) == 2
    assert "--out" in capsys.readouterr().err


def test_never_overwrites_without_force(tmp_path, capsys):
    out = tmp_path / "keep.csv"
    out.write_text("precious\n")
    assert main(["simulate", "--out", str(out), "--samples", "20"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert out.read_text() == "precious\n"
    assert main(["simulate", "--out", str(out), "--samples", "20", "--force"]) == 0
    assert len(pd.read_csv(out)) == 20


def test_refuses_to_write_over_its_input(tmp_path, capsys):
    src = tmp_path / "in.csv"
    main(["simulate", "--out", str(src), "--samples", "30"])
    before = src.read_bytes()
    assert main(["simulate", "--out", str(src), "--input", str(src), "--force"]) == 2
    assert "input" in capsys.readouterr().err
    assert src.read_bytes() == before


def test_help_speaks_valve(capsys):
    assert main(["simulate", "--help"]) == 0
    text = capsys.readouterr().out
    for word in ("stroke", "friction", "kPa", "--pressure-offset-kpa", "--input"):
        assert word in text


def test_simulate_fault_option_equals_the_api(tmp_path, capsys):
    out = tmp_path / "f.csv"
    args = ["simulate", "--out", str(out), "--samples", "400", "--seed", "2"]
    assert main([*args, "--fault", "friction:0.1:100:50", "--fault", "offset:-3:200"]) == 0
    assert "friction 5 % -> 10 % (ramp over 50 samples) from sample 100" in capsys.readouterr().err
    df = pd.read_csv(out)
    u = (df.pressure_kpa.to_numpy() - 20) / 80
    faults = [FaultSpec("friction", 0.1, 100, 50), FaultSpec("pressure_offset", -3.0, 200)]
    np.testing.assert_allclose(df.position, simulate(u, faults=faults), atol=1e-12)
    assert not np.allclose(df.position, simulate(u), atol=1e-3)
    dup = tmp_path / "d.csv"
    assert (
        main([*args[:1], "--out", str(dup), "--fault", "friction:0.1", "--fault-friction", "0.2"])
        == 2
    )
    assert "more than one friction fault" in capsys.readouterr().err
    assert not dup.exists()


@pytest.mark.parametrize("offset", ["-2", "-8"])
def test_simulate_with_an_offset_from_sample_0_starts_at_rest(tmp_path, offset):
    out = tmp_path / "o.csv"
    args = ["simulate", "--out", str(out), "--samples", "300", "--seed", "3"]
    assert main([*args, "--pressure-offset-kpa", offset]) == 0
    df = pd.read_csv(out)
    u = (df.pressure_kpa.to_numpy() - 20) / 80
    start = np.clip(u[0] + float(offset) / 80, 0, 1)
    assert df.position[0] == pytest.approx(start, abs=1e-12)
    assert df.position[1] == pytest.approx(start, abs=1e-12)
