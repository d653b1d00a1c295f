"""Wide and long layouts, time-stamp kinds, column choice, units and ranges."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from valvewatch._errors import DataError
from valvewatch.data import read_dataset


def _wide(tmp_path, t, p, x, name="w.csv", tcol="time_s"):
    f = tmp_path / name
    pd.DataFrame({tcol: t, "pressure_kpa": p, "position": x}).to_csv(f, index=False)
    return f


def test_long_layout_equals_wide(tmp_path, signals):
    t, p, x = signals
    stamps = pd.Timestamp("2025-01-02T03:04:05Z") + pd.to_timedelta(t, "s")
    iso = stamps.strftime("%Y-%m-%dT%H:%M:%S.%f+00:00")
    long = pd.concat(
        [
            pd.DataFrame({"Tag": "FIC101.OP", "Timestamp": iso, "Value": p, "Quality": "Good"}),
            pd.DataFrame({"Tag": "FIC101.ZT", "Timestamp": iso, "Value": x, "Quality": "Good"}),
        ]
    ).sample(frac=1.0, random_state=0)  # rows of both tags shuffled together
    long = long.sort_values("Timestamp", kind="stable")
    f = tmp_path / "long.csv"
    long.to_csv(f, index=False)
    ds = read_dataset(f, input_col="FIC101.OP", output_col="ZT", time_col="Timestamp")
    assert ds.report.layout == "long"
    np.testing.assert_allclose(ds.time_s, t, atol=1e-6)
    np.testing.assert_allclose(ds.input_eng, p)
    np.testing.assert_allclose(ds.output_eng, x)
    assert ds.report.time_kind == "datetime-utc"


def test_long_layout_bad_quality_is_missing_and_counted(tmp_path):
    rows = [("cv", i, 50.0 + i, "Good") for i in range(10)]
    rows += [("x", i, 0.5, "Bad" if i in (3, 4) else "Good") for i in range(10)]
    f = tmp_path / "q.csv"
    pd.DataFrame(rows, columns=["tag", "time", "value", "quality"]).to_csv(f, index=False)
    ds = read_dataset(f, input_col="cv", output_col="x", time_col="time", layout="long")
    assert ds.report.status_counts == {"Bad": 2}
    assert ds.report.missing == {"cv": 0, "x": 2}
    assert ds.n_samples == 10 and ds.report.filled == 2  # a 3 s step <= 3 dt is bridged


def test_long_layout_tags_sampled_at_different_times(tmp_path):
    rows = [("u", 0.5 * i, 20 + 4 * i) for i in range(21)]
    rows += [("y", 1.0 * i + 0.25, 0.1 * i) for i in range(10)]
    f = tmp_path / "l.csv"
    pd.DataFrame(rows, columns=["name", "t", "value"]).to_csv(f, index=False)
    ds = read_dataset(f, input_col="u", output_col="y", time_col="t", dt=0.5, output_range=(0, 1))
    # grid starts where both signals exist (0.25 s) and is linear in each
    np.testing.assert_allclose(ds.time_s, 0.25 + 0.5 * np.arange(ds.n_samples))
    np.testing.assert_allclose(ds.input_eng, 20 + 8 * ds.time_s)
    np.testing.assert_allclose(ds.output_eng, 0.1 * (ds.time_s - 0.25), atol=1e-12)


@pytest.mark.parametrize(
    "fmt",
    [
        "%Y-%m-%dT%H:%M:%S.%f",
        "%Y-%m-%d %H:%M:%S.%f",
        "%Y-%m-%dT%H:%M:%S.%f+02:00",
        "%Y-%m-%dT%H:%M:%S.%fZ",
    ],
)
def test_iso_time_stamps(tmp_path, signals, fmt):
    t, p, x = signals
    stamps = (pd.Timestamp("2024-03-31 00:59:50") + pd.to_timedelta(t, "s")).strftime(fmt)
    ds = read_dataset(_wide(tmp_path, stamps, p, x, tcol="timestamp"))
    np.testing.assert_allclose(ds.time_s, t, atol=1e-6)
    assert ds.dt == pytest.approx(0.5)


def test_mixed_utc_offsets_give_one_time_line(tmp_path):
    # the same instants written in two zones (a DST change in local time with offsets)
    stamps = ["2024-10-27T02:59:59+02:00", "2024-10-27T01:00:00+00:00", "2024-10-27T02:00:01+01:00"]
    ds = read_dataset(_wide(tmp_path, stamps, [50, 60, 70], [0.1, 0.2, 0.3], tcol="time"))
    np.testing.assert_allclose(ds.time_s, [0, 1, 2])


def test_custom_time_format(tmp_path):
    stamps = ["13.12.2026 07:39:31", "13.12.2026 07:39:32", "13.12.2026 07:39:33"]
    f = _wide(tmp_path, stamps, [50, 60, 70], [0.1, 0.2, 0.3], tcol="time")
    for fmt in (None, "%d.%m.%Y %H:%M:%S"):
        ds = read_dataset(f, time_format=fmt)
        np.testing.assert_allclose(ds.time_s, [0, 1, 2])


def test_columns_by_position_and_by_base_name(tmp_path, signals):
    t, p, x = signals
    f = tmp_path / "c.csv"
    pd.DataFrame({"t [s]": t, "P_in [kPa]": p, "Z (fraction)": x}).to_csv(f, index=False)
    a = read_dataset(f, input_col=1, output_col=2, time_col=0)
    b = read_dataset(f, input_col="p_in", output_col="Z", time_col="t")
    c = read_dataset(f, input_col="1", output_col="2", time_col="0")
    for ds in (a, b, c):
        np.testing.assert_allclose(ds.u, (p - 20) / 80)
        np.testing.assert_allclose(ds.time_s, t)


@pytest.mark.parametrize(
    ("header", "scale", "expected"),
    [
        ("I [mA]", lambda z: 4 + 16 * z, (4, 20)),
        ("CV [%]", lambda z: 100 * z, (0, 100)),
        ("P_kpa", lambda z: 20 + 80 * z, (20, 100)),
        ("P (psi)", lambda z: 3 + 12 * z, (3, 15)),
        ("P [bar]", lambda z: 0.2 + 0.8 * z, (0.2, 1.0)),
    ],
)
def test_input_units_from_header(tmp_path, header, scale, expected):
    z = np.linspace(0, 1, 11)
    f = tmp_path / "u.csv"
    pd.DataFrame({"time_s": np.arange(11.0), header: scale(z), "X [%]": 100 * z}).to_csv(
        f, index=False
    )
    ds = read_dataset(f, input_col=header, output_col="X [%]")
    assert (ds.input_map.low, ds.input_map.high) == pytest.approx(expected)
    np.testing.assert_allclose(ds.u, z, atol=1e-12)
    np.testing.assert_allclose(ds.y, z, atol=1e-12)


def test_reversed_ranges_for_a_fail_open_valve(tmp_path):
    # % closing: 0 % is fully open; map 100 -> 0 so that y is the opening
    closing = np.array([0.0, 25.0, 100.0])
    f = _wide(tmp_path, [0, 1, 2], [100.0, 60.0, 20.0], closing)
    ds = read_dataset(f, input_range=(100, 20), output_range=(100, 0))
    np.testing.assert_allclose(ds.u, [0, 0.5, 1])
    np.testing.assert_allclose(ds.y, [1, 0.75, 0])
    np.testing.assert_allclose(ds.output_eng, closing)


def test_units_given_as_options_and_ranges_override(tmp_path):
    f = _wide(tmp_path, [0, 1, 2], [4.0, 12.0, 20.0], [0.0, 50.0, 100.0])
    ds = read_dataset(f, input_unit="mA", output_unit="%")
    np.testing.assert_allclose(ds.u, [0, 0.5, 1])
    np.testing.assert_allclose(ds.y, [0, 0.5, 1])
    ds = read_dataset(f, input_range=(0, 20), output_unit="%")
    np.testing.assert_allclose(ds.u, [0.2, 0.6, 1])


def test_values_outside_range_name_line_and_option(tmp_path):
    f = _wide(tmp_path, [0, 1, 2], [50.0, 50.0, 50.0], [0.2, 1.5, 0.3])
    with pytest.raises(DataError, match=r"line 3: 1.5\); use output_range=\(LO, HI\)"):
        read_dataset(f)


def test_no_time_column_uses_dt(tmp_path):
    f = tmp_path / "n.csv"
    f.write_text("pressure_kpa,position\n50,0.5\n60,0.6\n")
    ds = read_dataset(f, dt=0.2)
    np.testing.assert_allclose(ds.time_s, [0, 0.2])
    with pytest.raises(DataError, match="give the sample time with dt"):
        read_dataset(f)


def test_input_only_record(tmp_path):
    f = tmp_path / "i.csv"
    f.write_text("time_s,pressure_kpa\n0,50\n1,60\n")
    ds = read_dataset(f, require_output=False)
    assert ds.y is None and ds.n_samples == 2
