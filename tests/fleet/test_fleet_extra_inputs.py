"""Extra measured inputs in a fleet manifest: the same columns as ``train``'s options."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch._errors import DataError
from valvewatch.excitation import band_limited_uniform
from valvewatch.fleet import ManifestError, read_manifest
from valvewatch.fleet._work import detect_valve, train_valve


def _record(path: Path, seed: int, n: int) -> None:
    """A valve whose position depends on its demand and on a supply pressure (kPa)."""
    g = np.random.default_rng(seed)
    u, v = band_limited_uniform(n, rng=g), band_limited_uniform(n, rng=g)
    x = np.empty(n)
    x[0] = 0.5
    for k in range(1, n):
        z = 0.7 * (x[k - 1] - 0.5) + 0.6 * (u[k - 1] - 0.5) + 0.6 * (v[k - 1] - 0.5)
        x[k] = 0.5 + 0.4 * np.tanh(2.5 * z)
    frame = pd.DataFrame(
        {
            "time_s": np.arange(n) * 1.0,
            "pressure_kpa": 20 + 80 * u,
            "supply_kpa": 200 + 200 * v,
            "position": x + 0.002 * g.standard_normal(n),
        }
    )
    frame.to_csv(path, index=False)


@pytest.mark.slow
def test_a_manifest_row_trains_and_scores_a_multi_input_valve(tmp_path: Path) -> None:
    _record(tmp_path / "a.csv", 1, 4000)
    (tmp_path / "m.csv").write_text(
        "valve,path,sigmoids,starts,extra-input-col\nA,a.csv,4,1,supply_kpa\nB,a.csv,4,1,\n"
    )
    rows = read_manifest(tmp_path / "m.csv").valves
    assert rows[0].train.extra_input_col == ("supply_kpa",)
    multi, single = train_valve(rows[0]), train_valve(rows[1])
    assert multi.model.network.n_extra_inputs_ == 1 and single.model.network.n_extra_inputs_ == 0
    assert multi.validation_fit_pct > 97.0 > 70.0 > single.validation_fit_pct
    res = detect_valve(rows[0], multi.model)
    assert res.summary["samples"] == 4000
    assert int(res.windows["faulty"].sum()) <= 1  # a healthy record
    # the stored column is missing from the record that is scored: a clear error
    pd.read_csv(tmp_path / "a.csv").drop(columns=["supply_kpa"]).to_csv(
        tmp_path / "a.csv", index=False
    )
    with pytest.raises(DataError, match="no column 'supply_kpa'"):
        detect_valve(rows[0], multi.model)


def test_extra_input_columns_are_checked_with_the_manifest(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("time_s,pressure_kpa,position\n0,50,0.5\n")
    (tmp_path / "m.csv").write_text(
        "valve,path,extra-input-col,extra-input-range,extra-input-lags\n"
        'A,a.csv,"P1,P2","0,10",1\n'
        "B,a.csv,P1,x,0\n"
    )
    with pytest.raises(ManifestError) as info:
        read_manifest(tmp_path / "m.csv")
    got = [(p.line, p.column) for p in info.value.problems]
    assert got == [(2, "extra-input-range"), (3, "extra-input-range"), (3, "extra-input-lags")]
