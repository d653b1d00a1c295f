"""A record's summary (:func:`valvewatch.data.record_summary`), as ``inspect --json``."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.data import ReadOptions, read_dataset, record_summary


def test_the_summary_has_the_report_and_each_signals_statistics(tmp_path) -> None:
    path = tmp_path / "r.csv"
    t = np.r_[np.arange(0.0, 10.0, 0.5), np.arange(30.0, 35.0, 0.5)]  # a gap at 10..30 s
    p = np.linspace(20.0, 100.0, t.size)
    x = np.linspace(0.0, 1.0, t.size)
    path.write_text(
        "time_s,pressure_kpa,position\n"
        + "".join(f"{a},{b},{c}\n" for a, b, c in zip(t, p, x, strict=True))
    )
    ds = read_dataset(path, ReadOptions())
    s = record_summary(ds)
    assert s["samples"] == 30 and s["selected_samples"] == 30
    assert s["selected_segments"] == [[0, 20], [20, 30]]
    assert s["segment_lengths"] == {"count": 2, "min": 10, "max": 20}
    assert s["duration_s"] == pytest.approx(34.5)
    inp = s["input"]
    assert inp["column"] == "pressure_kpa" and inp["range"] == [20.0, 100.0]
    assert inp["engineering"]["min"] == 20.0 and inp["engineering"]["max"] == 100.0
    assert inp["normalised"]["mean"] == pytest.approx(0.5)
    assert s["output"]["normalised"]["std"] == pytest.approx(float(np.std(x)))
    later = record_summary(read_dataset(path, ReadOptions(start=30.0)))
    assert later["samples"] == 30 and later["selected_samples"] == 10
