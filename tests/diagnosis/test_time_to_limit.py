"""The time left until a ramping fault reaches a maintenance limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.diagnosis import diagnose, identify_valve, time_to_limit
from valvewatch.diagnosis._time_to_limit import hours_to_limit
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

DT = 0.1
NOISE = 0.002
N, WARM = 800, 100
HOURS = (N + WARM) * DT / 3600


def test_known_answers() -> None:
    assert hours_to_limit(10.0, 2.0, 15.0, healthy=5.0) == 2.5
    assert hours_to_limit(-3.0, -0.5, -5.0) == 4.0  # a minimum below the healthy 0
    assert hours_to_limit(16.0, 2.0, 15.0, healthy=5.0) == 0.0  # already past it
    assert hours_to_limit(15.0, 2.0, 15.0, healthy=5.0) == 0.0  # at it
    assert hours_to_limit(10.0, -1.0, 15.0, healthy=5.0) is None  # healing
    assert hours_to_limit(10.0, 0.0, 15.0, healthy=5.0) is None  # not moving


@given(
    size=st.floats(-50, 50),
    rate=st.floats(-20, 20).filter(lambda r: abs(r) > 1e-3),
    gap=st.floats(0.01, 100),
)
def test_the_size_grown_for_the_time_left_is_the_limit(size: float, rate: float, gap: float):
    limit = size + math.copysign(gap, rate)  # a limit ahead of the ramp
    healthy = size - math.copysign(1.0, rate)  # on the other side: the limit bounds it
    hours = hours_to_limit(size, rate, limit, healthy)
    assert hours is not None and hours > 0
    assert size + rate * hours == pytest.approx(limit, rel=1e-9, abs=1e-9)
    # running the other way it never gets there
    assert hours_to_limit(size, -rate, limit, healthy) is None


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_limit_that_is_not_a_number_is_refused(bad: float) -> None:
    with pytest.raises(ParameterError, match="limit"):
        hours_to_limit(10.0, 1.0, bad)


def test_a_limit_at_the_healthy_value_is_refused() -> None:
    with pytest.raises(ParameterError, match="healthy"):
        hours_to_limit(10.0, 1.0, 5.0, healthy=5.0)


@pytest.fixture(scope="module")
def ramp_diagnosis():
    """A friction ramp from the paper valve's 5 % to 10 % of stroke over the record."""
    g = np.random.default_rng(0)
    u = band_limited_uniform(3000, rng=g)
    healthy = identify_valve(u, simulate(u, ValveParams(), dt=DT, noise_std=NOISE, rng=g), DT,
                             rng=0)  # fmt: skip
    g = np.random.default_rng(21)
    u = band_limited_uniform(N + WARM, rng=g)
    fault = FaultSpec("friction", 0.10, 0, N + WARM)
    y = simulate(u, ValveParams(), dt=DT, faults=[fault], noise_std=NOISE, rng=g)
    return diagnose(u[WARM:], y[WARM:], DT, healthy)


def test_a_simulated_friction_ramp_reaches_the_limit_when_its_true_rate_says(ramp_diagnosis):
    h = ramp_diagnosis.hypothesis("friction")
    assert h.mode == "ramp"
    true_rate = 5.0 / HOURS  # % of stroke per hour
    t = time_to_limit(h, 20.0)  # 10 % more friction than now
    assert not t.reached and t.unit == h.unit
    assert t.hours == pytest.approx(10.0 / true_rate, rel=0.15)
    assert t.interval_h is not None
    assert t.interval_h[0] <= t.hours <= t.interval_h[1]
    assert t.interval_h[0] <= 10.0 / true_rate <= t.interval_h[1]
    d = t.to_dict()
    assert d["fault"] == "friction" and d["hours"] == t.hours and d["limit"] == 20.0
    # a limit the valve has passed, and one below the healthy value it moves away from
    assert time_to_limit(h, 8.0).reached and time_to_limit(h, 8.0).hours == 0.0
    away = time_to_limit(h, 2.0)
    assert away.hours is None and away.interval_h is None


def test_a_constant_fault_has_no_time_to_a_limit(ramp_diagnosis):
    const = next(h for h in ramp_diagnosis.hypotheses if h.mode == "constant")
    with pytest.raises(ParameterError, match="ramp"):
        time_to_limit(const, 20.0)
