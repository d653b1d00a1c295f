"""A diagnosis whatever the input's unit: a controller output in % is diagnosed as a pressure is."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.diagnosis import PhysicalFit, diagnose, identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, simulate


@pytest.fixture(scope="module")
def records():
    u = band_limited_uniform(3000, rng=1)
    y = simulate(u, noise_std=0.002, rng=2)
    u2 = band_limited_uniform(1600, rng=5)
    yf = simulate(u2, faults=[FaultSpec("pressure_offset", -5.0, 800)], noise_std=0.002, rng=6)
    return u, y, u2, yf


def test_a_percent_input_is_diagnosed_like_a_pressure(records):
    u, y, u2, yf = records
    kpa = identify_valve(u, y, 0.1, rng=0)
    pct = identify_valve(u, y, 0.1, rng=0, input_range_kpa=(0.0, 100.0), input_unit="%")
    assert pct.friction == kpa.friction and pct.offset == kpa.offset  # the same valve
    assert "input offset" in pct.describe() and " % (" in pct.describe()
    d_kpa, d_pct = diagnose(u2, yf, 0.1, kpa, onset=True), diagnose(u2, yf, 0.1, pct, onset=True)
    assert d_kpa.best.fault == d_pct.best.fault == "pressure_offset"
    assert d_kpa.best.unit == "kPa" and d_pct.best.unit == "%"
    # -5 kPa of an 80 kPa span is -6.25 % of the input
    assert d_pct.best.size == pytest.approx(d_kpa.best.size * 100 / 80, rel=1e-6)
    assert "-6.2 %" in d_pct.best.sentence and "kPa" not in d_pct.best.sentence


def test_the_unit_round_trips_and_a_pressure_fit_is_written_as_before(records):
    u, y, _, _ = records
    pct = identify_valve(u, y, 0.1, rng=0, input_range_kpa=(0.0, 100.0), input_unit="%")
    assert PhysicalFit.from_dict(json.loads(json.dumps(pct.to_dict()))) == pct
    kpa = identify_valve(u, y, 0.1, rng=0)
    assert "input_unit" not in kpa.to_dict()
    assert PhysicalFit.from_dict(kpa.to_dict()).input_unit == "kPa"


def test_a_bad_unit_is_refused(records):
    u, y, _, _ = records
    with pytest.raises(ParameterError, match="input_unit"):
        identify_valve(u, y, 0.1, rng=0, input_unit="")


@pytest.mark.slow
def test_records_identical_after_normalisation_get_identical_thresholds():
    from valvewatch.closedloop import Historian, LoadDisturbance, simulate_loop
    from valvewatch.diagnosis import PhysicalDetector

    rec = simulate_loop(1200.0, load=LoadDisturbance(walk_std=0.1),
                        historian=Historian(position_noise_std=0.002), rng=3)  # fmt: skip
    kpa = PhysicalDetector.train(rec.u, rec.y, rec.dt)
    pct = PhysicalDetector.train(rec.u, rec.y, rec.dt, input_range_kpa=(0.0, 100.0),
                                 input_unit="%")  # fmt: skip
    a = kpa.judge(rec.u, rec.y, rec.dt).windows
    b = pct.judge(rec.u, rec.y, rec.dt).windows
    assert np.array_equal(a.threshold, b.threshold) and a.verdict == b.verdict
    assert pct.fit.input_unit == "%"
