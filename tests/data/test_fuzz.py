"""Whatever bytes a file holds, the reader gives a Dataset or a DataError, nothing else."""

from __future__ import annotations

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from valvewatch._errors import DataError
from valvewatch.data import Dataset, read_dataset

SUFFIXES = (".csv", ".txt", ".tsv", ".mat", ".parquet")
CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(
        [
            "",
            "Bad",
            "I/O Timeout",
            "NaN",
            "abc",
            '"',
            '"x,y"',
            "1,5",
            "2024-01-01T00:00:00Z",
            "2024-13-45",
            "-",
            "1e400",
            " 50 ",
            "\u00e9",
            "time_s",
            "pressure_kpa",
        ]
    ),
)
HEADERS = st.lists(
    st.sampled_from(["time_s", "pressure_kpa", "position", "time", "CV [%]", "x", ""]),
    min_size=1,
    max_size=5,
)


def _read(path) -> Dataset | None:
    try:
        ds = read_dataset(path)
    except DataError as exc:
        assert "\n" not in str(exc), str(exc)
        assert str(path) in str(exc) or str(exc).startswith("--"), str(exc)
        return None
    assert isinstance(ds, Dataset)
    assert np.all(np.isfinite(ds.u)) and ds.y is not None and np.all(np.isfinite(ds.y))
    assert ds.segments[0][0] == 0 and ds.segments[-1][1] == ds.n_samples
    return ds


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.binary(max_size=3000), suffix=st.sampled_from(SUFFIXES))
def test_random_bytes(tmp_path, data, suffix):
    f = tmp_path / f"f{suffix}"
    f.write_bytes(data)
    _read(f)
    assert f.read_bytes() == data


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.binary(min_size=1, max_size=200), at=st.integers(0, 10_000))
def test_damaged_real_files(tmp_path, data, at):
    for suffix in (".parquet", ".mat"):
        good = tmp_path / f"good{suffix}"
        if suffix == ".parquet":
            pd.DataFrame(
                {"time_s": np.arange(20.0), "pressure_kpa": 50.0, "position": 0.5}
            ).to_parquet(good)
        else:
            import scipy.io

            scipy.io.savemat(good, {"time_s": np.arange(20.0), "pressure_kpa": np.full(20, 50.0),
                                    "position": np.full(20, 0.5)})  # fmt: skip
        raw = good.read_bytes()
        k = at % len(raw)
        bad = tmp_path / f"bad{suffix}"
        bad.write_bytes(raw[:k] + data + raw[k + len(data) :])
        _read(bad)


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    header=HEADERS,
    rows=st.lists(st.lists(CELLS, min_size=0, max_size=6), max_size=25),
    sep=st.sampled_from([",", ";", "\t", "|"]),
    eol=st.sampled_from(["\n", "\r\n"]),
)
def test_random_csv_like_text(tmp_path, header, rows, sep, eol):
    text = eol.join([sep.join(header)] + [sep.join(r) for r in rows]) + eol
    f = tmp_path / "f.csv"
    f.write_text(text, encoding="utf-8")
    _read(f)


@settings(
    max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    t=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=30),
    p=st.lists(st.floats(0, 120), min_size=30, max_size=30),
    x=st.lists(st.floats(-0.1, 1.1), min_size=30, max_size=30),
)
def test_random_numeric_tables(tmp_path, t, p, x):
    n = len(t)
    f = tmp_path / "n.csv"
    pd.DataFrame({"time_s": t, "pressure_kpa": p[:n], "position": x[:n]}).to_csv(f, index=False)
    ds = _read(f)
    if ds is not None:
        assert np.all(np.diff(ds.time_s) > 0)
        assert 0 <= ds.u.min() and ds.u.max() <= 1
