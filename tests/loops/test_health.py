"""The valve health figures against hand counts."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.data import LoopRecord
from valvewatch.loops import count_reversals, valve_health


def test_a_triangle_travels_twice_its_swing_per_period_and_reverses_twice():
    up = np.linspace(40.0, 60.0, 51)
    op = np.concatenate([up, up[::-1][1:], up[1:], up[::-1][1:]])  # two periods
    h = valve_health(LoopRecord(op=op, pv=op.copy(), dt=2.0))
    assert h.travel_pct == pytest.approx(80.0)
    assert h.reversals == 3  # up, down, up, down: three changes of direction
    assert h.time_at_limits_s == 0.0 and h.signal == "op"


def test_noise_is_not_counted_as_reversals():
    g = np.random.default_rng(0)
    op = np.linspace(20.0, 80.0, 2000) + 0.05 * g.normal(size=2000)
    assert valve_health(LoopRecord(op=op, pv=op, dt=1.0)).reversals == 0


def test_time_at_the_limits_and_in_manual():
    op = np.r_[np.zeros(10), np.linspace(0, 100, 30), np.full(5, 100.0)]
    auto = np.ones(op.size, bool)
    auto[:7] = False
    h = valve_health(LoopRecord(op=op, pv=op, dt=3.0, auto=auto))
    # 10 + 1 samples at 0 % (the ramp starts there), 1 + 5 at 100 %
    assert h.time_at_limits_s == pytest.approx(17 * 3.0)
    assert h.time_in_manual_s == pytest.approx(7 * 3.0)


def test_a_measured_position_is_used_when_there_is_one():
    op = np.linspace(0, 50, 100)
    pos = np.r_[np.zeros(50), np.full(50, 25.0)]
    h = valve_health(LoopRecord(op=op, pv=op, dt=1.0, position=pos))
    assert h.signal == "position" and h.travel_pct == pytest.approx(25.0)


@settings(max_examples=50, deadline=None)
@given(x=st.lists(st.floats(-100, 100), min_size=2, max_size=100), band=st.floats(0.01, 50))
def test_reversals_never_exceed_the_direction_changes_of_the_signal(x, band):
    a = np.asarray(x)
    d = np.sign(np.diff(a))
    d = d[d != 0]
    changes = int(np.sum(d[1:] != d[:-1]))
    assert 0 <= count_reversals(a, band) <= changes
    assert count_reversals(a, 1e9) == 0
