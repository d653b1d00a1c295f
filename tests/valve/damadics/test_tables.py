"""The actuator parameters and the fault table against the DAMADICS documents."""

from __future__ import annotations

import math

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.valve.damadics import (
    A1,
    A2,
    A3,
    DAMADICS_FAULT_KINDS,
    DAMADICS_FAULTS,
    ActuatorFault,
    ActuatorParams,
    fault_signal,
    get_actuator,
)


def test_a3_bench_set_is_the_standard_20_to_100_kpa():
    lo, hi = A3.bench_set_pa
    # k = 60892 N/m, x0 = 9.525 mm, Ae = 290 cm^2, m g = 19.62 N
    assert lo == pytest.approx((60892 * 0.009525 - 19.62) / 0.029)
    assert lo == pytest.approx(19.3e3, rel=0.01)
    assert hi == pytest.approx(99.3e3, rel=0.01)


@pytest.mark.parametrize("act", [A1, A2])
def test_a1_a2_servomotor_from_the_specification(act):
    assert act.diaphragm_area_m2 == pytest.approx(0.129)  # 1290 cm^2
    assert act.supply_pa == pytest.approx(140e3)
    lo, hi = act.bench_set_pa
    w = act.moving_mass_kg * 9.81 / act.diaphragm_area_m2
    assert lo + w == pytest.approx(20e3)
    assert hi + w == pytest.approx(100e3)


def test_a1_kv_gives_the_design_flow_and_a2_its_flow_range():
    # process specification Table 1: Kv 550, 50 kPa across the valve, 986 kg/m^3 -> ~392 m^3/h
    q = 100 * A1.kv * math.sqrt(0.05 / 986.0)
    assert q == pytest.approx(391.7, rel=0.01)
    # A2 (Kv undocumented): its 0..80 t/h range is the open flow at the same design drop
    assert 100 * A2.kv * math.sqrt(0.05 / 986.0) == pytest.approx(80.0, rel=0.01)


def test_get_actuator_by_name_and_tag():
    assert get_actuator("a1") is A1
    assert get_actuator("FC57_03") is A2
    assert get_actuator("damadics-a3") is A3
    with pytest.raises(ParameterError, match="'actuator'"):
        get_actuator("A4")


def test_bad_parameter_is_named():
    with pytest.raises(ParameterError, match="'kv' parameter of ActuatorParams"):
        ActuatorParams(kv=-1.0)


def test_fault_table_has_dablibs_19_faults_and_44_step1_scenarios():
    assert DAMADICS_FAULT_KINDS == tuple(f"f{i}" for i in range(1, len(DAMADICS_FAULTS) + 1))
    dablib = {k: d for k, d in DAMADICS_FAULTS.items() if d.dablib_table.startswith("Table")}
    assert tuple(dablib) == tuple(f"f{i}" for i in range(1, 20))  # the table's first rows
    n = sum(len(d.benchmark_abrupt) + (d.benchmark_ramp_s is not None)
            for d in dablib.values())  # fmt: skip
    assert n == 44
    assert {k for k, d in dablib.items() if d.benchmark_direction < 0} == {
        "f12",
        "f14",
        "f19",
    }
    ramps = {k: d.benchmark_ramp_s for k, d in dablib.items() if d.benchmark_ramp_s}
    assert ramps == {"f2": 86400, "f3": 86400, "f4": 3600, "f5": 86400, "f6": 86400,
                     "f9": 86400, "f11": 86400, "f13": 900, "f17": 3600, "f18": 86400}  # fmt: skip
    assert all(d.model == "damadics" for d in DAMADICS_FAULTS.values())


def test_fault_signal_abrupt_incipient_and_direction():
    t = np.array([0.0, 899.0, 900.0, 1350.0, 1800.0, 5000.0])
    ab = fault_signal(ActuatorFault("f19", 0.5, 900.0), t)
    np.testing.assert_allclose(ab, [0, 0, -0.5, -0.5, -0.5, -0.5])  # benchmark direction -1
    inc = fault_signal(ActuatorFault("f13", 1.0, 900.0, "incipient"), t)
    np.testing.assert_allclose(inc, [0, 0, 0, 0.5, 1.0, 1.0])  # 900 s ramp
    stop = fault_signal(ActuatorFault("f1", 0.25, 900.0, stop_s=1800.0), t)
    np.testing.assert_allclose(stop, [0, 0, 0.25, 0.25, 0, 0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kind": "f0", "strength": 0.5}, "'kind'"),
        ({"kind": "f1", "strength": 1.5}, "'strength'"),
        ({"kind": "f1", "strength": 0.5, "direction": -1}, "'direction'"),
        ({"kind": "f1", "strength": 0.5, "mode": "incipient"}, "'ramp_s'"),
        ({"kind": "f1", "strength": 0.5, "ramp_s": 10.0}, "'ramp_s'"),
        ({"kind": "f1", "strength": 0.5, "mode": "slow"}, "'mode'"),
    ],
)
def test_bad_fault_specs(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        ActuatorFault(**kwargs)
