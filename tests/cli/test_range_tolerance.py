"""A measured value slightly outside its range is a measurement: the 5 % tolerance."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.data import RANGE_TOLERANCE, read_dataset
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, simulate


def _write(path, u, y, dt=0.1):
    t = np.arange(u.size) * dt
    pd.DataFrame({"time_s": t, "pressure_kpa": 20 + 80 * u, "position": y}).to_csv(
        path, index=False
    )
    return str(path)


def _at_the_stops(n, seed, faults=()):
    """Demands a little beyond both ends, so the stem rests on its stops, noise 0.003."""
    g = np.random.default_rng(seed)
    demand = band_limited_uniform(n, low=-0.4, high=1.4, min_hold=30, max_hold=60, rng=g)
    u = np.clip(demand, -0.049, 1.049)
    y = simulate(u, faults=faults, noise_std=0.003, rng=g)
    return u, y


@pytest.mark.slow
def test_noisy_records_at_the_travel_stops_train_and_detect(tmp_path, capsys) -> None:
    u, y = _at_the_stops(2400, 1)
    uf, yf = _at_the_stops(1600, 2, faults=[FaultSpec("friction", 0.20, start_sample=800)])
    # the premise: both records hold positions below 0 and above 1, and inputs beyond 20..100
    for yy in (y, yf):
        assert (yy < 0).any() and (yy > 1).any()
    assert (u < 0).any() and (u > 1).any()
    healthy = _write(tmp_path / "healthy.csv", u, y)
    faulty = _write(tmp_path / "faulty.csv", uf, yf)
    model = tmp_path / "m.json"
    argv = ["-q", "train", healthy, "--out", str(model), "--sigmoids", "2", "--starts", "1"]
    assert main(argv) == 0
    assert main(["-q", "detect", str(model), faulty]) == 0
    assert "FAULTY" in capsys.readouterr().out


def test_values_kept_as_measured_inside_the_tolerance(tmp_path) -> None:
    f = tmp_path / "r.csv"
    f.write_text("time_s,pressure_kpa,position\n0,16.5,-0.049\n1,103.9,1.049\n2,60,0.5\n")
    ds = read_dataset(f)
    np.testing.assert_allclose(ds.y, [-0.049, 1.049, 0.5])
    np.testing.assert_allclose(ds.u, [(16.5 - 20) / 80, (103.9 - 20) / 80, 0.5])
    assert RANGE_TOLERANCE == 0.05


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("2,60,1.06", "column 'position' has 1 values outside 0..1 fraction beyond its 5 % "
         "tolerance, -0.05..1.05 (first at line 4: 1.06); use --output-range LO,HI"),
        ("2,60,-0.051", "(first at line 4: -0.051)"),
        ("2,104.5,0.5", "column 'pressure_kpa' has 1 values outside 20..100 kPa beyond its 5 % "
         "tolerance, 16..104 (first at line 4: 104.5); use --input-range LO,HI"),
    ],
)  # fmt: skip
def test_beyond_the_tolerance_is_the_clear_error(tmp_path, capsys, row, expected) -> None:
    f = tmp_path / "r.csv"
    f.write_text(f"time_s,pressure_kpa,position\n0,50,0.5\n1,60,0.5\n{row}\n")
    assert main(["-q", "train", str(f), "--out", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "m.json").exists()
