"""Loop records (OP, PV, SP, mode) from every format the data layer reads."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scipy.io

from valvewatch import DataError, ParameterError
from valvewatch.data import (
    LoopRecord,
    ReadOptions,
    loop_type_of_tag,
    read_dataset,
    read_loop,
)

N = 60
DT = 10.0


@pytest.fixture
def loop_frame() -> pd.DataFrame:
    k = np.arange(N)
    mode = np.where((k >= 20) & (k < 30), "MAN", "AUTO")
    return pd.DataFrame(
        {
            "time_s": DT * k,
            "FIC1.OP": 40 + 5 * np.sin(k / 5),
            "FIC1.PV": 100 + 10 * np.cos(k / 5),
            "FIC1.SP": np.full(N, 100.0),
            "FIC1.MODE": mode,
        }
    )


def _check_record(rec: LoopRecord, df: pd.DataFrame) -> None:
    np.testing.assert_allclose(rec.op, df["FIC1.OP"])
    np.testing.assert_allclose(rec.pv, df["FIC1.PV"])
    np.testing.assert_allclose(rec.sp, df["FIC1.SP"])
    assert rec.dt == DT and rec.n_samples == N
    assert rec.manual_samples == 10
    assert rec.segments == ((0, 20), (30, N))
    assert rec.tag == "FIC1" and rec.loop_type == "flow" and rec.loop_type_source == "tag"


def test_a_wide_csv_is_read_with_its_manual_stretch_left_out(tmp_path, loop_frame):
    f = tmp_path / "loop.csv"
    loop_frame.to_csv(f, index=False)
    rec = read_loop(f)
    _check_record(rec, loop_frame)
    assert rec.columns["mode"] == "FIC1.MODE"
    assert not rec.auto[20:30].any() and rec.auto[:20].all()


def test_parquet_and_mat_give_the_same_record(tmp_path, loop_frame):
    pq = tmp_path / "loop.parquet"
    loop_frame.to_parquet(pq, index=False)
    _check_record(read_loop(pq), loop_frame)
    mat = tmp_path / "loop.mat"
    numeric = loop_frame.assign(**{"FIC1.MODE": (loop_frame["FIC1.MODE"] == "AUTO") * 1.0})
    scipy.io.savemat(mat, {"rec": numeric.to_numpy()})
    rec = read_loop(mat, op_col=1, pv_col=2, sp_col=3, mode_col=4, tag="FIC1",
                    options=ReadOptions(time_col=0))  # fmt: skip
    np.testing.assert_allclose(rec.op, loop_frame["FIC1.OP"])
    assert rec.segments == ((0, 20), (30, N)) and rec.loop_type == "flow"


def test_a_long_historian_export_gives_the_same_record(tmp_path, loop_frame):
    rows = []
    stamps = pd.Timestamp("2024-06-27 21:55:00") + pd.to_timedelta(loop_frame["time_s"], "s")
    for col in ("FIC1.OP", "FIC1.PV", "FIC1.SP", "FIC1.MODE"):
        rows += [(col, s.isoformat(), v) for s, v in zip(stamps, loop_frame[col], strict=True)]
    f = tmp_path / "long.csv"
    pd.DataFrame(rows, columns=["tag", "time", "value"]).to_csv(f, index=False)
    rec = read_loop(f)
    _check_record(rec, loop_frame)
    assert rec.report.layout == "long" and rec.time_start == "2024-06-27T21:55:00"


def test_a_gap_splits_the_record_and_a_short_one_is_bridged(tmp_path, loop_frame):
    df = loop_frame.assign(**{"FIC1.MODE": "AUTO"})
    df.loc[5, "FIC1.PV"] = np.nan  # one missing sample: bridged
    df = df.drop(index=range(40, 45))  # 50 s without samples: a gap
    f = tmp_path / "gaps.csv"
    df.to_csv(f, index=False)
    rec = read_loop(f)
    assert rec.segments == ((0, 40), (40, 55))
    assert rec.report.filled == 1
    assert rec.pv[5] == pytest.approx(0.5 * (df["FIC1.PV"][4] + df["FIC1.PV"][6]))


def test_a_manual_stretch_is_never_bridged_even_when_short(tmp_path, loop_frame):
    df = loop_frame.assign(**{"FIC1.MODE": "AUTO"})
    df.loc[33, "FIC1.MODE"] = "MAN"
    f = tmp_path / "m.csv"
    df.to_csv(f, index=False)
    assert read_loop(f).segments == ((0, 33), (34, N))


def test_the_processdata_exports_read_without_options(stiction):
    index = pd.read_csv(stiction / "index.csv")
    kinds = {"FIC": "flow", "LIC": "level", "PIC": "pressure", "PDIC": "pressure",
             "AIC": "composition"}  # fmt: skip
    for _, row in index.iterrows():
        rec = read_loop(stiction / row.file)
        assert rec.report.file_format == "processdata"
        assert rec.tag == row.tag
        assert rec.loop_type == kinds[row.loop_type]
        assert rec.integrating == (row.loop_type == "LIC")
        assert abs(rec.n_samples - row.n) <= 1
        assert rec.op.min() == pytest.approx(row.op_min, rel=1e-6)
        assert rec.op.max() == pytest.approx(row.op_max, rel=1e-6)
        assert rec.manual_samples == 0
        assert rec.op_in_span == (row.op_max <= 105)


def test_an_op_beyond_the_span_is_kept_in_its_units_with_a_note(tmp_path, loop_frame):
    df = loop_frame.assign(**{"FIC1.OP": loop_frame["FIC1.OP"] * 10})
    f = tmp_path / "cascade.csv"
    df.to_csv(f, index=False)
    rec = read_loop(f)
    assert not rec.op_in_span
    np.testing.assert_allclose(rec.op, df["FIC1.OP"])
    assert any("not a % of the valve's span" in n for n in rec.report.notes)
    mapped = read_loop(f, op_range=(0, 1000))
    assert mapped.op_in_span
    np.testing.assert_allclose(mapped.op, loop_frame["FIC1.OP"])
    with pytest.raises(DataError, match="op_range"):
        read_loop(f, op_range=(0, 100))


def test_a_position_column_is_read_in_percent(tmp_path, loop_frame):
    df = loop_frame.assign(position=loop_frame["FIC1.OP"] / 100)
    f = tmp_path / "p.csv"
    df.to_csv(f, index=False)
    rec = read_loop(f)
    np.testing.assert_allclose(rec.position, loop_frame["FIC1.OP"])


def test_the_loop_type_is_given_or_read_from_the_tag(tmp_path, loop_frame):
    f = tmp_path / "l.csv"
    loop_frame.rename(columns=lambda c: c.replace("FIC1.", "")).to_csv(f, index=False)
    rec = read_loop(f)
    assert rec.tag is None and rec.loop_type is None and rec.loop_type_source == ""
    assert read_loop(f, loop_type="level").integrating
    assert read_loop(f, tag="2411LIC30501").loop_type == "level"
    with pytest.raises(ParameterError, match="'loop_type'"):
        read_loop(f, loop_type="steam")
    assert loop_type_of_tag("TIC-101") == "temperature"
    assert loop_type_of_tag("AIC90201") == "composition"
    assert loop_type_of_tag("PDIC10321") == "pressure"
    assert loop_type_of_tag(None) is None


def test_inspect_style_reading_of_an_export_takes_op_and_pv(stiction):
    f = next((stiction / "stiction_data").glob("*FIC20102*"))
    ds = read_dataset(f)
    assert ds.input_name.endswith(".MV") and ds.output_name.endswith(".PV")
    assert ds.input_map.unit == "%"
    assert any("process variable" in n for n in ds.report.notes)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("PROCESSDATA\tFIC1 Data\n", "cut short"),
        ("", "empty"),
        ("time_s,op,pv\n", "no data rows"),
        ("time_s,op,pv\n0,1,2\n10,x1,3\n", r"line 3, column 'op': not a number"),
        ("time_s,valve,flow\n0,1,2\n10,2,3\n", "no controller output"),
        ("time_s,op,flow\n0,1,2\n10,2,3\n", "no process variable"),
        ("time_s,op,pv\n0,1,2\n-10,2,3\n", "backwards"),
        ("time_s,op,pv\n0,1,2\n10,inf,3\n", "not finite"),
    ],
)
def test_bad_files_give_one_line_naming_what_is_wrong(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(DataError, match=match) as err:
        read_loop(f)
    assert str(f) in str(err.value) and "\n" not in str(err.value)


def test_a_truncated_export_is_read_to_its_last_whole_line(tmp_path, stiction):
    src = next((stiction / "stiction_data").glob("*FIC46005*")).read_bytes()
    f = tmp_path / "cut.txt"
    f.write_bytes(src[: len(src) // 2])
    rec = read_loop(f)
    assert 300 < rec.n_samples < 400
    f.write_bytes(src[: src.index(b"\n", 200)])  # only the preamble
    with pytest.raises(DataError, match=str(f)):
        read_loop(f)


def test_a_file_beyond_the_sample_limit_is_refused(tmp_path, loop_frame, monkeypatch):
    from valvewatch import _limits

    monkeypatch.setattr(_limits, "MAX_SAMPLES", 20)
    f = tmp_path / "big.csv"
    loop_frame.to_csv(f, index=False)
    with pytest.raises(DataError, match=r"limit|more than"):
        read_loop(f)
