"""A detection result carries its time axis: whole-record indices and wall-clock times."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.detection import CommonThreshold, TimeAxis, detect


class Echo:
    """A predictor that predicts the measured output minus a constant: residual 0.01."""

    na = 1

    def predict(self, u, y_init=None, mode="free-run"):
        return np.asarray(u, dtype=float) - 0.01


def test_indices_and_times_count_the_samples_a_gap_left_out():
    n = 40
    u = np.linspace(0.2, 0.8, n)
    y = u.copy()  # residual y - (u - 0.01) = 0.01 everywhere
    t = np.r_[np.arange(20) * 0.5, 100.0 + np.arange(20) * 0.5]
    axis = TimeAxis(t, dt=0.5, origin="2024-06-27T19:55:00+00:00", first_s=-5.0)
    res = detect(
        Echo(), u, y, CommonThreshold.from_threshold(1.0), window=10, segments=[(0, 20), (20, 40)],
        time=axis,
    )  # fmt: skip
    w = res.windows()
    assert [x["start"] for x in w] == [10, 20, 210, 220]  # (t - first_s) / dt
    assert [x["end"] - x["start"] for x in w] == [10] * 4
    assert w[2]["start_time"] == "2024-06-27T19:56:40+00:00"
    assert w[2]["end_time"] == "2024-06-27T19:56:45+00:00"
    # the first sample of a segment is the measured start: residual 0 there
    first = np.sqrt(0.9)
    assert [x["residual_rms_pct"] for x in w] == pytest.approx([first, 1.0, first, 1.0])
    # without a clock the times are seconds; without an axis there are none
    plain = res.with_time(TimeAxis(t, dt=0.5))
    assert plain.windows()[2]["start_time"] == 100.0 and plain.windows()[2]["start"] == 200
    bare = detect(Echo(), u, y, CommonThreshold.from_threshold(1.0), window=10)
    assert "start_time" not in bare.windows()[0] and bare.windows()[1]["start"] == 10


def test_first_faulty_window_reported_on_the_axis():
    u = np.full(30, 0.5)
    y = u.copy()
    y[20:] += 0.2
    axis = TimeAxis(np.arange(30) * 1.0 + 60.0, dt=1.0, first_s=0.0)
    res = detect(Echo(), u, y, CommonThreshold.from_threshold(0.1), window=10, time=axis)
    s = res.summary()
    assert s["first_faulty_start"] == 80 and s["first_faulty_time"] == 80.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"time_s": [], "dt": 1.0},
        {"time_s": [0.0, np.nan], "dt": 1.0},
        {"time_s": [0.0, 1.0], "dt": 0.0},
        {"time_s": [0.0, 1.0], "dt": 1.0, "first_s": 3.0},
        {"time_s": [0.0, 1.0], "dt": 1.0, "origin": "yesterday"},
    ],
)
def test_bad_axes_are_refused(kwargs):
    with pytest.raises(ParameterError):
        TimeAxis(**kwargs)


def test_an_axis_of_another_length_is_refused():
    res = detect(Echo(), np.full(20, 0.5), np.full(20, 0.5), CommonThreshold.from_threshold(1.0),
                 window=10)  # fmt: skip
    with pytest.raises(ParameterError, match="TimeAxis of 20 samples"):
        res.with_time(TimeAxis(np.arange(19.0), dt=1.0))
