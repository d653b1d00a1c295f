"""Whatever bytes a file holds, the reader gives a Dataset or a DataError, nothing else."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from valvewatch._errors import DataError
from valvewatch.data import RANGE_TOLERANCE, Dataset, read_dataset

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
@pytest.mark.slow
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
        # accepted values lie in the range widened by its tolerance (kept as measured)
        tol = RANGE_TOLERANCE + 1e-12
        for z in (ds.u, ds.y):
            assert -tol <= z.min() and z.max() <= 1 + tol


# Mutations of one valid file whose outcome is known. The signals are linear in time, so
# a missing cell bridged by linear interpolation has exactly its old value: every
# accepted mutation must give back the original record, every refused one a DataError.
N_ROWS = 30
_T = np.arange(N_ROWS) * 0.5
_P = 30.0 + 2.0 * np.arange(N_ROWS)  # kPa, inside 20..100
_X = 0.1 + 0.02 * np.arange(N_ROWS)  # fraction of stroke
MUTATIONS = ("none", "missing", "status", "blank", "duplicate", "semicolon", "spaces",
             "crlf", "out_of_range", "backwards", "text")  # fmt: skip
ACCEPTED = {"none", "missing", "status", "blank", "duplicate", "semicolon", "spaces", "crlf"}


def _rows(sep: str = ",", dec: str = ".") -> list[list[str]]:
    def num(v: float) -> str:
        return repr(float(v)).replace(".", dec)

    return [[num(t), num(p), num(x)] for t, p, x in zip(_T, _P, _X, strict=True)]


def _mutated(kind: str, k: int) -> str:
    sep, eol = ",", "\n"
    rows = _rows(";", ",") if kind == "semicolon" else _rows()
    if kind == "semicolon":
        sep = ";"
    if kind == "missing":
        rows[k][2] = ""
    elif kind == "status":
        rows[k][1] = "Bad"
    elif kind == "spaces":
        rows[k] = [f" {c} " for c in rows[k]]
    elif kind == "out_of_range":
        rows[k][2] = "1.5"
    elif kind == "backwards":
        rows[k], rows[k + 1] = rows[k + 1], rows[k]
    elif kind == "text":
        rows[k][1] = "fifty"
    lines = [sep.join(r) for r in rows]
    if kind == "duplicate":
        lines.insert(k, lines[k])
    elif kind == "blank":
        lines.insert(k, "")
    elif kind == "crlf":
        eol = "\r\n"
    return eol.join([sep.join(["time_s", "pressure_kpa", "position"]), *lines]) + eol


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(kind=st.sampled_from(MUTATIONS), k=st.integers(1, N_ROWS - 3))
def test_mutations_of_a_valid_file_are_read_right_or_refused(tmp_path, kind, k):
    f = tmp_path / "m.csv"
    f.write_text(_mutated(kind, k), encoding="utf-8")
    ds = _read(f)
    if kind not in ACCEPTED:
        assert ds is None, kind
        return
    assert ds is not None, kind
    assert ds.n_samples == N_ROWS and ds.segments == ((0, N_ROWS),)
    np.testing.assert_allclose(ds.time_s, _T, atol=1e-12)
    np.testing.assert_allclose(ds.u, (_P - 20.0) / 80.0, atol=1e-12)
    np.testing.assert_allclose(ds.y, _X, atol=1e-12)
    assert ds.report is not None
    assert ds.report.n_missing == (1 if kind in ("missing", "status") else 0)
    assert ds.report.duplicates == (1 if kind == "duplicate" else 0)


def test_most_random_valid_tables_are_accepted(tmp_path):
    # the random numeric tables above may all be refused; these are valid by construction
    rng = np.random.default_rng(0)
    accepted = 0
    for i in range(40):
        n = int(rng.integers(2, 50))
        t = np.cumsum(rng.uniform(0.05, 1.0, n))
        p = rng.uniform(20, 100, n)
        x = rng.uniform(0, 1, n)
        f = tmp_path / f"v{i}.csv"
        pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_csv(f, index=False)
        ds = _read(f)
        if ds is not None:
            accepted += 1
            assert ds.time_s[0] == pytest.approx(t[0]) and ds.time_s[-1] <= t[-1] + 1e-9
            assert 0 <= ds.u.min() and ds.u.max() <= 1 and 0 <= ds.y.min() and ds.y.max() <= 1
    assert accepted == 40
