"""Each file format and text dialect reads into the same Dataset."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scipy.io

from valvewatch.data import read_dataset, read_table, write_dataset


def _check(ds, t, p, x):
    np.testing.assert_allclose(ds.time_s, t)
    np.testing.assert_allclose(ds.u, (p - 20) / 80, atol=1e-12)
    np.testing.assert_allclose(ds.y, x, atol=1e-12)
    assert ds.dt == pytest.approx(0.5)
    assert ds.segments == ((0, t.size),)
    assert not ds.report.resampled


def _lines(rows, sep, dec="."):
    def f(v):
        s = repr(float(v))
        return s.replace(".", dec) if dec != "." else s

    return "\n".join(sep.join(f(v) for v in r) for r in rows) + "\n"


def test_plain_csv_is_read_exactly(tmp_path, signals):
    t, p, x = signals
    f = tmp_path / "a.csv"
    pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_csv(f, index=False)
    ds = read_dataset(f)
    _check(ds, t, p, x)
    assert ds.report.delimiter == "comma" and ds.report.decimal == "."


@pytest.mark.parametrize(
    ("sep", "dec", "name"),
    [(";", ",", "semicolon"), ("\t", ".", "tab"), ("\t", ",", "tab"), (";", ".", "semicolon")],
)
def test_delimiter_and_decimal_are_detected(tmp_path, signals, sep, dec, name):
    t, p, x = signals
    f = tmp_path / "a.txt"
    f.write_text(
        sep.join(["time_s", "pressure_kpa", "position"])
        + "\n"
        + _lines(zip(t, p, x, strict=True), sep, dec)
    )
    ds = read_dataset(f)
    _check(ds, t, p, x)
    assert ds.report.delimiter == name and ds.report.decimal == dec


def test_header_with_units_unit_row_and_preamble(tmp_path, signals):
    t, p, x = signals
    f = tmp_path / "export.csv"
    body = _lines(zip(t, p, 100 * x, strict=True), ";", ",")
    f.write_text(
        "Exported from the plant historian\nLoop FIC101\n\n"
        "Zeit;Druck (kPa);X [%]\ns;kPa;%\n" + body,
        encoding="utf-8",
    )
    ds = read_dataset(f, input_col="Druck", output_col="X", time_col="Zeit")
    _check(ds, t, p, x)
    assert ds.output_map.unit == "%" and (ds.output_map.low, ds.output_map.high) == (0, 100)
    assert ds.input_map.unit == "kPa"
    assert ds.report.header_line == 4 and ds.report.skipped_lines == (5,)


def test_utf8_bom_and_utf16_exports(tmp_path, signals):
    t, p, x = signals
    text = "time_s\tpressure_kpa\tposition\n" + _lines(zip(t, p, x, strict=True), "\t")
    for enc in ("utf-8-sig", "utf-16"):
        f = tmp_path / f"{enc}.tsv"
        f.write_text(text, encoding=enc)
        _check(read_dataset(f), t, p, x)


def test_blank_lines_are_skipped_and_lines_counted(tmp_path):
    f = tmp_path / "b.csv"
    f.write_text("time_s,pressure_kpa,position\n0,50,0.5\n\n1,60,0.6\n2,70,0.7\n")
    ds = read_dataset(f)
    np.testing.assert_allclose(ds.input_eng, [50, 60, 70])
    assert "1 blank lines skipped" in ds.report.notes


def test_parquet_with_datetime_column(tmp_path, signals):
    t, p, x = signals
    stamps = pd.Timestamp("2024-06-27 21:55:00", tz="Europe/Berlin") + pd.to_timedelta(t, "s")
    f = tmp_path / "a.parquet"
    pd.DataFrame({"time": stamps, "pressure_kpa": p, "position": x}).to_parquet(f)
    ds = read_dataset(f)
    _check(ds, t, p, x)
    assert ds.report.time_kind == "datetime-utc"
    assert ds.report.time_start.startswith("2024-06-27T19:55:00")


@pytest.mark.parametrize("orient", ["rows", "columns"])
def test_mat_matrix_by_rows_or_columns(tmp_path, signals, orient):
    t, p, x = signals
    m = np.vstack([t, p, x])
    f = tmp_path / "a.mat"
    scipy.io.savemat(f, {"rec": m if orient == "rows" else m.T, "other": np.arange(3.0)})
    ds = read_dataset(f, input_col=1, output_col=2, time_col=0, mat_var="rec")
    _check(ds, t, p, x)
    # the shorter side is taken as channels without being told
    ds2 = read_dataset(f, input_col="1", output_col="2", time_col="0", mat_channels="auto")
    _check(ds2, t, p, x)
    forced = read_dataset(
        f, input_col=1, output_col=2, dt=0.5, time_col=None, mat_channels=orient, mat_var="rec"
    )
    np.testing.assert_allclose(forced.u, (p - 20) / 80)


def test_mat_vectors_are_named_channels(tmp_path, signals):
    t, p, x = signals
    f = tmp_path / "v.mat"
    scipy.io.savemat(f, {"time_s": t, "pressure_kpa": p.reshape(-1, 1), "position": x})
    _check(read_dataset(f), t, p, x)


def test_processdata_historian_export(tmp_path):
    rows = "".join(
        f"2024-06-27 21:{55 + i // 6:02d}:{(i % 6) * 10:02d}\t{40 + i}\t{0.5 + i / 100}\t0.5\t1\n"
        for i in range(12)
    )
    f = tmp_path / "loop.txt"
    f.write_text(
        "PROCESSDATA\tFIC1 Data\tyyyy-MM-dd HH:mm:ss\r\n4\t10\t2024-06-27 21:55:00\t12\r\n"
        "tagname\tFIC1.MV\tFIC1.PV\tFIC1.SV\tFIC1.MODE\r\ndesc\tout\tflow\tsp\tAut\r\n"
        "fsMax=1\tfsMin=0\r\n" + rows.replace("\n", "\r\n")
    )
    ds = read_dataset(f, input_col="MV", output_col="PV", input_unit="%", output_range=(0, 1))
    assert ds.report.file_format == "processdata"
    assert ds.n_samples == 12 and ds.dt == 10
    np.testing.assert_allclose(ds.input_eng, 40 + np.arange(12))
    np.testing.assert_allclose(ds.time_s, 10 * np.arange(12))
    assert ds.report.time_start == "2024-06-27T21:55:00"


def test_write_dataset_round_trip(tmp_path, signals):
    t, p, x = signals
    src = tmp_path / "a.csv"
    pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_csv(src, index=False)
    ds = read_dataset(src)
    for ext in ("csv", "parquet"):
        out = tmp_path / f"b.{ext}"
        write_dataset(ds, out)
        back = read_dataset(out)
        np.testing.assert_allclose(back.u, ds.u, atol=1e-9)
        np.testing.assert_allclose(back.y, ds.y, atol=1e-9)


def test_read_table_keeps_header_names(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("a;b [%]\n1,5;2\n")
    df = read_table(f)
    assert list(df.columns) == ["a", "b [%]"]
    assert df.iloc[0, 0] == 1.5


def test_damadics_mat_and_csv_agree(damadics):
    mat = read_dataset(
        damadics / "OneHourTestData_ExampleII.mat",
        input_col=5, output_col=6, time_col=0, input_unit="%", output_unit="%",
    )  # fmt: skip
    csv = read_dataset(
        damadics / "OneHourTestData_ExampleII.csv",
        input_col="LC74_20CV_pct", output_col="LC74_20X_pct",
    )  # fmt: skip
    assert mat.n_samples == csv.n_samples == 3600 and mat.dt == csv.dt == 1.0
    np.testing.assert_array_equal(mat.u, csv.u)
    np.testing.assert_array_equal(mat.y, csv.y)
    assert csv.input_map.unit == "%" and csv.output_map.high == 100
    assert 0.39 < mat.u.min() < mat.u.max() < 0.79


def test_stictiongpt_exports_read_op_as_input_and_pv_as_output(stiction):
    index = pd.read_csv(stiction / "index.csv")
    for _, row in index.head(12).iterrows():
        ds = read_dataset(
            stiction / row.file, input_col="MV", output_col="PV", input_range=(0, 100),
            output_range=(row.pv_min - 1, row.pv_max + 1),
        )  # fmt: skip
        assert ds.report.file_format == "processdata"
        expected_dt = 10.0 if "," in str(row.dt_s) else float(row.dt_s)  # "0,10,20": irregular
        assert ds.dt == pytest.approx(expected_dt)
        assert ds.input_eng.min() == pytest.approx(row.op_min, rel=1e-6)
        assert ds.input_eng.max() == pytest.approx(row.op_max, rel=1e-6)
        assert abs(ds.n_samples - row.n) <= 1
