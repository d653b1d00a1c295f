"""Irregular stamps, duplicates, gaps, historian status texts and missing stretches."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch._errors import DataError
from valvewatch.data import read_dataset


def _csv(tmp_path, t, p, x, name="r.csv"):
    f = tmp_path / name
    pd.DataFrame({"time_s": t, "pressure_kpa": p, "position": x}).to_csv(f, index=False)
    return f


def test_jittered_stamps_are_resampled_linearly_exactly_for_a_ramp(tmp_path):
    rng = np.random.default_rng(1)
    t = np.arange(200) * 1.0 + rng.uniform(-0.3, 0.3, 200)
    t[0] = 0.0
    f = _csv(tmp_path, t, 30 + 0.2 * t, 0.1 + 0.002 * t)
    ds = read_dataset(f, dt=1.0)
    assert ds.report.resampled and ds.report.dt_source == "given"
    np.testing.assert_allclose(np.diff(ds.time_s), 1.0)
    np.testing.assert_allclose(ds.input_eng, 30 + 0.2 * ds.time_s, atol=1e-9)
    np.testing.assert_allclose(ds.output_eng, 0.1 + 0.002 * ds.time_s, atol=1e-12)


def test_previous_policy_holds_the_earlier_sample(tmp_path):
    f = _csv(tmp_path, [0.0, 1.0, 3.0], [20.0, 40.0, 100.0], [0.0, 0.5, 1.0])
    lin = read_dataset(f, dt=1.0)
    prev = read_dataset(f, dt=1.0, resample="previous")
    np.testing.assert_allclose(lin.input_eng, [20, 40, 70, 100])
    np.testing.assert_allclose(prev.input_eng, [20, 40, 40, 100])
    assert lin.report.filled == 1


def test_dt_is_the_median_step_and_regular_rows_are_untouched(tmp_path, signals):
    t, p, x = signals
    ds = read_dataset(_csv(tmp_path, t, p, x))
    assert ds.dt == 0.5 and not ds.report.resampled
    np.testing.assert_array_equal(ds.input_eng, ds.input_map.denormalise((p - 20) / 80))


@pytest.mark.parametrize(
    ("policy", "expected"),
    [("last", [50, 70, 80]), ("first", [50, 60, 80]), ("mean", [50, 65, 80])],
)
def test_duplicate_time_stamps(tmp_path, policy, expected):
    f = _csv(tmp_path, [0, 1, 1, 2], [50.0, 60.0, 70.0, 80.0], [0.1, 0.2, 0.3, 0.4])
    ds = read_dataset(f, duplicates=policy)
    np.testing.assert_allclose(ds.input_eng, expected)
    assert ds.report.duplicates == 1 and ds.n_samples == 3


def test_duplicate_time_stamps_can_be_refused(tmp_path):
    f = _csv(tmp_path, [0, 1, 1, 2], [50.0, 60.0, 70.0, 80.0], [0.1, 0.2, 0.3, 0.4])
    with pytest.raises(DataError, match=r"line 4.*repeats"):
        read_dataset(f, duplicates="error")


def test_a_long_gap_splits_the_record_and_is_never_bridged(tmp_path):
    t = np.r_[np.arange(10.0), np.arange(30.0, 40.0)]
    p = np.r_[np.full(10, 30.0), np.full(10, 90.0)]
    ds = read_dataset(_csv(tmp_path, t, p, p / 100))
    assert ds.segments == ((0, 10), (10, 20))
    assert ds.report.gaps == ((9.0, 30.0),)
    # no value between the two levels was invented
    assert set(np.round(ds.input_eng, 9)) == {30.0, 90.0}
    parts = ds.iter_segments()
    assert [p.n_samples for p in parts] == [10, 10]
    assert parts[1].time_s[0] == 30.0


def test_max_gap_decides_what_is_bridged(tmp_path):
    t = np.r_[np.arange(5.0), np.arange(9.0, 14.0)]  # a 5 s step
    f = _csv(tmp_path, t, 20 + 4 * t, t / 20)
    assert len(read_dataset(f).segments) == 2  # default: 3 dt
    ds = read_dataset(f, max_gap=5.0)
    assert ds.segments == ((0, 14),) and ds.report.filled == 4
    np.testing.assert_allclose(ds.input_eng, 20 + 4 * np.arange(14.0))


def test_historian_status_texts_are_missing_and_counted(tmp_path):
    f = tmp_path / "s.csv"
    cv = ["50", "Bad", "52", "I/O Timeout", "", "", "", "", "58", "Shutdown", "60", "comm fail"]
    x = ["0.5"] * 12
    x[6] = "Bad Input"
    text = "time_s,pressure_kpa,position\n" + "".join(
        f"{i},{a},{b}\n" for i, (a, b) in enumerate(zip(cv, x, strict=True))
    )
    f.write_text(text)
    ds = read_dataset(f)
    r = ds.report
    assert r.status_counts == {
        "Bad": 1, "I/O Timeout": 1, "empty": 4, "Shutdown": 1, "comm fail": 1, "Bad Input": 1,
    }  # fmt: skip
    assert r.missing == {"pressure_kpa": 8, "position": 1}
    # samples 3..7 are a missing stretch of 6 s > 3 s: a gap; single missing cells are bridged
    assert ds.segments == ((0, 3), (3, 6))
    np.testing.assert_allclose(ds.time_s, [0, 1, 2, 8, 9, 10])
    np.testing.assert_allclose(ds.input_eng, [50, 51, 52, 58, 59, 60])


def test_extra_missing_values(tmp_path):
    f = tmp_path / "m.csv"
    f.write_text("time_s,pressure_kpa,position\n0,50,0.5\n1,FROZEN,0.5\n2,60,0.5\n")
    with pytest.raises(DataError, match="FROZEN"):
        read_dataset(f)
    ds = read_dataset(f, missing_values=["frozen"])
    np.testing.assert_allclose(ds.input_eng, [50, 55, 60])
    assert ds.report.status_counts == {"FROZEN": 1}


def test_rows_without_time_are_dropped(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text("time_s,pressure_kpa,position\n0,50,0.5\n,55,0.5\n1,60,0.5\n")
    ds = read_dataset(f)
    assert ds.report.rows_without_time == 1 and ds.n_samples == 2


def test_naive_local_time_repeating_an_hour_is_refused_with_a_hint(tmp_path):
    stamps = ["2024-10-27 02:59:00", "2024-10-27 02:00:00"]
    f = tmp_path / "dst.csv"
    pd.DataFrame({"time": stamps, "pressure_kpa": [50, 50], "position": [0.5, 0.5]}).to_csv(
        f, index=False
    )
    with pytest.raises(DataError, match="daylight-saving"):
        read_dataset(f)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.floats(0.2, 3.0), min_size=2, max_size=40),
    a=st.floats(-1, 1),
    b=st.floats(20, 100),
    gap=st.floats(0.5, 4.0),
)
def test_resampling_a_line_is_exact_and_never_crosses_a_gap(tmp_path_factory, steps, a, b, gap):
    t = np.r_[0.0, np.cumsum(steps)]
    p = np.clip(b + a * t, 20, 100)
    if not np.all(np.diff(p) * np.sign(a) >= 0):
        return
    f = _csv(tmp_path_factory.mktemp("h"), t, b + a * t, np.full(t.size, 0.5))
    try:
        ds = read_dataset(f, dt=0.5, max_gap=gap, input_range=(-1000, 1000))
    except DataError as exc:
        assert "no sample time has every signal" in str(exc)
        return
    np.testing.assert_allclose(ds.input_eng, b + a * ds.time_s, atol=1e-9)
    for seg in ds.iter_segments():
        # every sample of a segment lies within max_gap of a real sample on each side
        i = np.searchsorted(t, seg.time_s + 1e-9, side="right") - 1
        j = np.minimum(i + 1, t.size - 1)
        on = np.isclose(t[i], seg.time_s, atol=1e-6)
        assert np.all(on | (t[j] - t[i] <= gap + 1e-6))
        np.testing.assert_allclose(np.diff(seg.time_s), 0.5)


def test_a_stray_stamp_far_away_adds_a_sample_not_a_grid(tmp_path):
    # a stray stamp far in the future once made a grid of billions of samples: the grid
    # now covers only the stretches without a long gap, so it grows with the samples
    f = tmp_path / "far.csv"
    rows = "0,50,0.5\n1,55,0.5\n2,60,0.5\n3,60,0.5\n1e10,70,0.5\n"
    f.write_text("time_s,pressure_kpa,position\n" + rows)
    ds = read_dataset(f)
    assert ds.n_samples == 5 and ds.segments == ((0, 4), (4, 5))
    assert ds.time_s[-1] == 1e10 and ds.dt == 1.0
    np.testing.assert_allclose(ds.u, (np.array([50, 55, 60, 60, 70]) - 20) / 80)


def test_a_grid_beyond_the_sample_limit_is_refused_before_it_is_made(tmp_path, monkeypatch):
    from valvewatch import _limits

    f = tmp_path / "dense.csv"
    f.write_text("time_s,pressure_kpa,position\n0,50,0.5\n1,55,0.5\n2.5,60,0.5\n4,60,0.5\n")
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 1000)
    assert read_dataset(f, dt=0.01, max_gap=2.0).n_samples == 401  # resampled to 0.01 s
    message = r"dense.csv: the time stamps span 4 s, which at dt 0.001 s would be 4e\+03 samples"
    with pytest.raises(DataError, match=message + r" \(the limit is 1,000 samples"):
        read_dataset(f, dt=0.001, max_gap=2.0)


@pytest.mark.parametrize("where", [None, 1, 63, 64, 65, 199])
def test_is_regular_in_chunks_agrees_with_all_steps_at_once(monkeypatch, where) -> None:
    """is_regular looks at the steps a chunk at a time; a bad step anywhere (at a chunk's
    edge too) or a NaN time makes the record irregular, as with all the steps at once."""
    from valvewatch.data import _time

    monkeypatch.setattr(_time, "_REGULAR_CHUNK", 64)
    t = np.arange(200) * 0.1
    for bad in (0.05, np.nan):
        tt = t.copy()
        if where is not None:
            tt[where] += bad
        step = np.diff(tt)
        want = bool(np.max(np.abs(step - 0.1)) <= 1e-3 * 0.1)
        assert _time.is_regular(tt, 0.1) is want
        assert want is (where is None)
    assert _time.is_regular(t[:1], 0.1) and _time.is_regular(t[:0], 0.1)
