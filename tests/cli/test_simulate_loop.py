"""`valvewatch simulate --loop` through main([...])."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.closedloop import Historian, paper_valve, simulate_loop
from valvewatch.valve import FaultSpec, ValveParams


def test_loop_writes_the_contract_columns_and_equals_the_api(tmp_path, capsys):
    out = tmp_path / "loop.csv"
    argv = ["simulate", "--loop", "--out", str(out), "--duration", "300", "--seed", "4",
            "--friction", "0.07", "--fault", "offset:-3:1000", "--noise-std", "0.002",
            "--quantum", "0.001"]  # fmt: skip
    assert main(argv) == 0
    df = pd.read_csv(out)
    assert list(df.columns) == ["time_s", "sp", "pv", "op", "pressure_kpa", "position"]
    rec = simulate_loop(
        300.0, valve=paper_valve(ValveParams(friction=0.07),
                                 [FaultSpec("pressure_offset", -3.0, 1000)]),
        historian=Historian(position_noise_std=0.002, quantum=0.001), rng=4,
    )  # fmt: skip
    np.testing.assert_allclose(df.position, rec.position, atol=1e-9)
    np.testing.assert_allclose(df.op, rec.op, rtol=1e-9)
    np.testing.assert_allclose(df.pressure_kpa, 20 + 0.8 * df.op, rtol=1e-9)
    assert "wrote" in capsys.readouterr().out


def test_loop_with_manual_stretch_has_a_mode_column_and_historian_sampling(tmp_path):
    out = tmp_path / "loop.parquet"
    argv = ["simulate", "--loop", "--out", str(out), "--duration", "600", "--manual", "100:200",
            "--record-every", "1", "--record-mode", "mean", "--loop-type", "level",
            "--load-walk", "0.2", "--spikes", "0.01", "--frozen-per-hour", "6"]  # fmt: skip
    assert main(argv) == 0
    df = pd.read_parquet(out)
    assert list(df.columns)[-1] == "mode" and len(df) == 600
    assert set(df["mode"]) == {0, 1}
    assert (df["mode"][(df.time_s >= 100) & (df.time_s < 200)] == 0).all()


@pytest.mark.slow
def test_loop_drives_the_damadics_actuator(tmp_path):
    out = tmp_path / "d.csv"
    argv = ["simulate", "--loop", "--valve", "damadics", "--out", str(out), "--duration", "120",
            "--loop-type", "flow", "--dt", "0.5"]  # fmt: skip
    assert main(argv) == 0
    df = pd.read_csv(out)
    assert len(df) == 240 and df.position.between(0, 1).all()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--record-every", "0.15"], "--record-every"),
        (["--loop-type", "boiler"], "--loop-type"),
        (["--manual", "200:100"], "--manual"),
        (["--duration", "0"], "--duration"),
        (["--adc-bits", "8"], "--quantum"),
        (["--spikes", "2"], "--spikes"),
        (["--valve", "damadics", "--fault", "friction:0.1"], "paper"),
        (["--input", "x.csv"], "--input"),
    ],
)
def test_bad_loop_options_give_one_line_and_status_2(tmp_path, capsys, argv, needle):
    out = tmp_path / "o.csv"
    code = main(["simulate", "--loop", "--out", str(out), *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert needle in err and "Traceback" not in err
    assert not out.exists()


def test_loop_never_overwrites_without_force(tmp_path, capsys):
    out = tmp_path / "keep.csv"
    out.write_text("precious\n")
    assert main(["simulate", "--loop", "--out", str(out), "--duration", "10"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert out.read_text() == "precious\n"


def test_help_speaks_loops(capsys):
    assert main(["simulate", "--help"]) == 0
    text = capsys.readouterr().out
    for word in ("--loop", "setpoint", "controller", "historian", "dead time", "--quantum"):
        assert word in text
