"""Selecting a time span of a record: ``Dataset.between`` and ``--start``/``--end``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch import DataError
from valvewatch.cli import main
from valvewatch.data import Dataset, read_dataset


def _record(n: int = 100, dt: float = 0.5) -> Dataset:
    t = 1000.0 + np.arange(n) * dt
    return Dataset(u=np.linspace(0, 1, n), y=np.linspace(1, 0, n), dt=dt, time_s=t)


def test_between_is_half_open_in_seconds_from_the_first_sample() -> None:
    ds = _record()
    part = ds.between(10.0, 20.0)
    assert part.n_samples == 20
    assert part.time_s is not None and part.time_s[0] == 1010.0 and part.time_s[-1] == 1019.5
    np.testing.assert_array_equal(part.u, ds.u[20:40])
    assert part.segments == ((0, 20),)
    # the two halves together are the record
    a, b = ds.between(None, 25.0), ds.between(25.0, None)
    np.testing.assert_array_equal(np.concatenate([a.u, b.u]), ds.u)


def test_between_keeps_gaps_as_segments() -> None:
    ds = _record()
    ds = Dataset(u=ds.u, y=ds.y, dt=ds.dt, time_s=ds.time_s, segments=((0, 30), (40, 100)))
    part = ds.between(10.0, 30.0)  # samples 20..59: the end of one segment, the start of the next
    assert part.segments == ((0, 10), (20, 40))
    assert [s.n_samples for s in part.iter_segments()] == [10, 20]


@pytest.mark.parametrize(
    ("start", "end", "text"),
    [(60.0, None, "no samples between 60 s and the end"), (10.0, 5.0, "not after its start")],
)
def test_between_refuses_empty_selections(start, end, text) -> None:
    with pytest.raises(DataError, match=text):
        _record().between(start, end)


def test_cli_start_end_select_the_samples(tmp_path, capsys) -> None:
    f = tmp_path / "rec.csv"
    t = np.arange(200) * 0.1
    f.write_text(
        "time_s,pressure_kpa,position\n"
        + "".join(f"{a:.1f},{50 + 10 * np.sin(a):.4f},0.5\n" for a in t)
    )
    before = f.read_bytes()
    assert main(["inspect", str(f), "--start", "5", "--end", "15", "--json"]) == 0

    out = json.loads(capsys.readouterr().out)
    assert out["selected_samples"] == 100
    full = read_dataset(f)
    assert full.n_samples == 200
    # a selection past the end is an error naming the file, exit 2, one line
    assert main(["inspect", str(f), "--start", "50"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(f) in err[0] and "no samples between 50 s" in err[0]
    assert main(["inspect", str(f), "--start", "5", "--end", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--end 2 must be after --start 5" in err
    assert f.read_bytes() == before
