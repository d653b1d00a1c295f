"""Maintenance limits at detection: checked before any work, forecast from the ramp the
diagnosis reports, and said in words without a number when there is no such ramp."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.diagnosis import Diagnosis, PhysicalFit, diagnose, identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.pipeline import LimitForecast, check_limits, forecast_limits
from valvewatch.valve import FaultSpec, ValveParams, simulate

DT = 0.1
NOISE = 0.002
N, WARM = 800, 100
HOURS = (N + WARM) * DT / 3600  # the ramp's length


@pytest.fixture(scope="module")
def healthy() -> PhysicalFit:
    g = np.random.default_rng(0)
    u = band_limited_uniform(3000, rng=g)
    y = simulate(u, ValveParams(), dt=DT, noise_std=NOISE, rng=g)
    return identify_valve(u, y, DT, rng=0)


def _diagnosis(healthy: PhysicalFit, fault: FaultSpec, seed: int) -> Diagnosis:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(N + WARM, rng=g)
    y = simulate(u, ValveParams(), dt=DT, faults=[fault], noise_std=NOISE, rng=g)
    return diagnose(u[WARM:], y[WARM:], DT, healthy)


@pytest.fixture(scope="module")
def ramp(healthy: PhysicalFit) -> Diagnosis:
    """Friction from the paper valve's 5 % to 10 % of stroke over the record."""
    return _diagnosis(healthy, FaultSpec("friction", 0.10, 0, N + WARM), 21)


@pytest.fixture(scope="module")
def constant(healthy: PhysicalFit) -> Diagnosis:
    """Friction at 10 % of stroke throughout."""
    return _diagnosis(healthy, FaultSpec("friction", 0.10), 22)


def test_limits_are_kind_value_pairs_from_a_mapping_or_pairs(healthy: PhysicalFit) -> None:
    assert check_limits({"friction": 20}, healthy) == (("friction", 20.0),)
    pairs = [("friction", 15.0), ("friction", 20.0), ("pressure_offset", -10.0)]
    assert check_limits(pairs, healthy) == tuple(pairs)
    assert check_limits(None, healthy) == () and check_limits({}, healthy) == ()


@pytest.mark.parametrize(
    ("limits", "words"),
    [
        ({"frction": 20.0}, "KIND one of friction, pressure_offset"),
        ({"healthy": 1.0}, "KIND one of friction"),
        ({"friction": math.nan}, "a finite number"),
        ({"pressure_offset": -math.inf}, "a finite number"),
        ({"friction": True}, "a finite number"),
        ({"pressure_offset": 0.0}, "other than the healthy valve's pressure offset (0)"),
        ({"sensor_gain": 1.0}, "other than the healthy valve's sensor gain (1)"),
    ],
)
def test_a_bad_limit_is_refused_naming_it(
    healthy: PhysicalFit, limits: dict[str, float], words: str
) -> None:
    ((kind, value),) = limits.items()
    with pytest.raises(ParameterError, match="limits") as info:
        check_limits(limits, healthy)
    assert info.value.parameter == "limits" and info.value.shown == f"{kind}={value:g}"
    assert words in str(info.value)


def test_a_limit_at_the_healthy_friction_is_refused(healthy: PhysicalFit) -> None:
    with pytest.raises(ParameterError, match="healthy valve's friction"):
        check_limits({"friction": 100 * healthy.friction}, healthy)
    # without a healthy fit there is nothing to compare with, and no diagnosis to come
    assert check_limits({"friction": 100 * healthy.friction}, None) != ()


def test_the_time_to_a_limit_of_a_friction_ramp_is_the_true_one(
    ramp: Diagnosis, healthy: PhysicalFit
) -> None:
    (f,) = forecast_limits([("friction", 20.0)], ramp, "", healthy)
    assert isinstance(f, LimitForecast) and f.forecast is not None
    true_rate = 5.0 / HOURS  # % of stroke per hour
    assert f.forecast.hours == pytest.approx(10.0 / true_rate, rel=0.15)  # 10 % now
    lo, hi = f.forecast.interval_h or (math.nan, math.nan)
    assert lo <= f.forecast.hours <= hi
    assert f.note.startswith("friction reaches 20 % of stroke in about ")
    assert f.note.endswith(" h)") and f.unit == "% of stroke"
    d = f.to_dict()
    assert set(d) == {"fault", "limit", "unit", "note", "forecast"}
    assert d["forecast"] == f.forecast.to_dict() and d["forecast"]["reached"] is False


def test_a_limit_already_passed_or_never_approached(ramp: Diagnosis, healthy: PhysicalFit) -> None:
    past, away = forecast_limits([("friction", 7.0), ("friction", 2.0)], ramp, "", healthy)
    assert past.forecast is not None and past.forecast.reached and past.forecast.hours == 0.0
    assert past.note.startswith("friction is already at or past 7 % of stroke (about ")
    # 2 % is below the healthy 5 %: a minimum, which a rising friction moves away from
    assert away.forecast is not None and away.forecast.hours is None
    assert away.note.startswith("friction does not reach 2 % of stroke: its ramp moves away")


def test_no_ramp_of_the_kind_says_why_without_a_time(
    ramp: Diagnosis, constant: Diagnosis, healthy: PhysicalFit
) -> None:
    assert constant.best.fault == "friction" and constant.best.mode == "constant"
    (c,) = forecast_limits([("friction", 20.0)], constant, "", healthy)
    assert c.forecast is None
    assert c.note.startswith("no friction ramp found, so no time to 20 % of stroke (the ")
    assert "fits friction as a constant size, about 9.99 % of stroke, not a ramp)" in c.note
    (o,) = forecast_limits([("pressure_offset", -10.0)], ramp, "", healthy)
    assert o.forecast is None and o.unit == "kPa"
    assert o.note == (
        "no pressure offset ramp found, so no time to -10 kPa (the diagnosed fault is "
        "friction, not pressure_offset)"
    )
    (u,) = forecast_limits([("friction", 20.0)], replace(ramp, unknown=True), "", healthy)
    assert u.forecast is None and u.note.endswith("(the diagnosis is an unknown fault)")
    why = "no diagnosis: no window is faulty"
    (n,) = forecast_limits([("friction", 20.0)], None, why, None)
    assert n.forecast is None and n.unit == "% of stroke"
    assert n.note == f"no friction ramp found, so no time to 20 % of stroke ({why})"
    for f in (c, o, u, n):
        assert " h" not in f.note and f.to_dict()["forecast"] is None
