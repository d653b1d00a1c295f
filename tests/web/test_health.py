"""The valve health figures on synthetic traces with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch._errors import ParameterError
from valvewatch.web._health import (
    backlash_travel,
    residual_projection,
    signature_cells,
    valve_health,
)

DAY = 86400.0


def _stroke(dt: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """100 s shut, a 10 s stroke to fully open, 100 s open."""
    t = np.arange(0.0, 210.0, dt)
    return t, np.clip((t - 100.0) * 10.0, 0.0, 100.0)


def test_one_stroke():
    t, y = _stroke()
    h = valve_health(t, y)
    # the backlash of 1 % follows from 0.5 % to 99.5 %
    assert h.travel_pct == pytest.approx(99.5)
    assert h.reversals == 0 and h.cycles == 0
    assert h.time_at_low_s == pytest.approx(100.1, abs=1e-6)  # 100 s and the first 0.1 s up
    assert h.time_at_high_s == pytest.approx(100.1, abs=1e-6)
    assert sum(h.histogram_s) == pytest.approx(h.seconds) == pytest.approx(210.0)
    assert h.histogram_s[0] == pytest.approx(100.5) and h.histogram_s[-1] == pytest.approx(100.5)


def test_engineering_units_are_turned_into_percent_of_stroke():
    t, y = _stroke()
    h = valve_health(t, 4.0 + y * 0.16, position_range=(4.0, 20.0))  # 4..20 mA
    assert h.travel_pct == pytest.approx(99.5)
    assert h.time_at_high_s == pytest.approx(100.1, abs=1e-6)


def test_a_gap_neither_adds_travel_nor_time():
    t = np.r_[np.arange(0.0, 10.0, 0.1), 1000.0 + np.arange(0.0, 10.0, 0.1)]
    y = np.r_[np.full(100, 10.0), np.full(100, 90.0)]  # shut before the gap, open after
    h = valve_health(t, y)
    assert h.travel_pct == 0.0 and h.reversals == 0
    assert h.seconds == pytest.approx(20.0)


def test_noise_inside_the_deadband_is_no_travel():
    g = np.random.default_rng(3)
    t = np.arange(0.0, 100.0, 0.1)
    h = valve_health(t, 50.0 + g.uniform(-0.4, 0.4, t.size))
    assert h.travel_pct < 0.4 and h.reversals == 0


def test_sine_cycles_are_counted():
    t = np.arange(0.0, 1000.0, 0.1)
    x = 50 + 40 * np.sin(2 * np.pi * t / 100)
    travel, reversals = backlash_travel(x, 1.0)
    assert reversals == 20  # 10 cycles
    # 50 up to 89.5, 19 half cycles between 10.5 and 89.5, then 10.5 up to the end less 0.5
    assert travel == pytest.approx(39.5 + 19 * 79 + (x[-1] - 0.5 - 10.5), abs=1e-6)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0.0, 100.0), min_size=2, max_size=200), st.floats(0.0, 5.0))
def test_travel_never_exceeds_the_path_and_a_zero_deadband_is_the_path(xs, deadband):
    x = np.array(xs)
    travel, reversals = backlash_travel(x, deadband)
    path = float(np.abs(np.diff(x)).sum())
    assert 0.0 <= travel <= path + 1e-9
    assert backlash_travel(x, 0.0)[0] == pytest.approx(path)
    assert 0 <= reversals <= x.size - 2


def test_bad_arguments_name_themselves():
    t, y = _stroke()
    with pytest.raises(ParameterError, match="position_range"):
        valve_health(t, y, position_range=(5.0, 5.0))
    with pytest.raises(ParameterError, match="deadband"):
        backlash_travel(y, -1.0)


def test_the_signature_is_a_path_broken_at_gaps():
    u, y = [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]
    joined = signature_cells(u, y, cells=4)
    assert joined["samples"] == 4
    assert list(zip(joined["x"], joined["y"], strict=True)) == [
        (c, c) for c in (0.125, 0.375, 0.625, 0.875)
    ]
    broken = signature_cells(u, y, cells=4, t=[0.0, 1.0, 2.0, 100.0])
    assert list(zip(broken["x"], broken["y"], strict=True)) == [(0.125, 0.125), (0.875, 0.875)]
    assert signature_cells([], [], cells=4)["x_range"] is None


def _windows(days: float, slope: float, noise: float, rng: int) -> tuple[np.ndarray, np.ndarray]:
    g = np.random.default_rng(rng)
    t = 1.8e9 + np.arange(0.0, days * DAY, 600.0)
    return t, 1.0 + slope * (t - t[0]) / DAY + g.normal(0.0, noise, t.size)


def test_a_rising_residual_is_projected_to_its_limit():
    t, r = _windows(20.0, 0.1, 0.05, rng=1)  # 1.0 % rising 0.1 % a day: 3.0 % now
    p = residual_projection(t, r, 5.0)
    assert p["trend"] == "rising"
    assert p["slope_pct_per_day"] == pytest.approx(0.1, rel=0.05)
    assert p["level_pct"] == pytest.approx(3.0, abs=0.05)
    assert p["days_to_limit"] == pytest.approx(20.0, rel=0.05)
    assert p["words"].startswith("reaches the limit in about 20 days")


def test_a_flat_residual_has_no_trend_and_few_windows_none_either():
    t, r = _windows(20.0, 0.0, 0.05, rng=2)
    p = residual_projection(t, r, 5.0)
    assert p["trend"] == "none" and p["days_to_limit"] is None
    few = residual_projection(t[:5], r[:5], 5.0)
    assert few["trend"] == "too few windows" and few["words"].startswith("no trend")


def test_a_residual_above_its_limit_is_there_now():
    t, r = _windows(5.0, 0.5, 0.05, rng=3)  # 3.5 % at the end
    p = residual_projection(t, r, 2.0)
    assert p["days_to_limit"] == 0.0 and p["words"].startswith("at the limit now")
