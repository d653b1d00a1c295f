"""The Step I scenarios and DGen's signals, checked against the benchmark documents."""

import csv
import os
import re
from pathlib import Path

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.evaluation.damadics._record import dgen_record
from valvewatch.evaluation.damadics._scenarios import (
    DGEN_CV,
    DGEN_P1_PA,
    DGEN_P2_PA,
    DGEN_SIGNALS,
    STEP1_SCENARIOS,
    dgen_inputs,
    find_scenario,
)
from valvewatch.valve.damadics import ACTUATORS, DAMADICS_FAULTS

_DEFAULT = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
BENCH = Path(os.environ.get("VALVEWATCH_SHARED_DATA", str(_DEFAULT))) / "damadics-benchmark"


def _doc(rel: str) -> Path:
    p = BENCH / rel
    if not p.is_file():
        pytest.skip(f"the DAMADICS benchmark documents ({rel}) are not in the shared data folder")
    return p


#: The scenarios of DABLib's own faults (Table 29 of its help); a fault the table adds
#: beyond them (not one of DABLib's) brings scenarios of its own, after these.
DABLIB = tuple(
    s for s in STEP1_SCENARIOS if DAMADICS_FAULTS[s.fault].dablib_table.startswith("Table")
)


def test_there_are_44_scenarios_34_abrupt_10_incipient():
    assert len(DABLIB) == 44
    assert sum(s.mode == "abrupt" for s in DABLIB) == 34
    inc = [s for s in DABLIB if s.mode == "incipient"]
    assert len(inc) == 10
    assert all(s.strength == 1.0 for s in inc)
    assert len({s.label for s in STEP1_SCENARIOS}) == len(STEP1_SCENARIOS)
    assert STEP1_SCENARIOS[: len(DABLIB)] == DABLIB  # DABLib's first, in its order


def test_incipient_groups_by_development_time():
    by_fd: dict[float, set[str]] = {}
    for s in DABLIB:
        if s.mode == "incipient":
            by_fd.setdefault(s.t_fd, set()).add(s.fault)
    assert by_fd == {
        86400.0: {"f2", "f3", "f5", "f6", "f9", "f11", "f18"},
        3600.0: {"f4", "f17"},
        900.0: {"f13"},
    }


def test_big_only_faults_and_no_abrupt_faults():
    abrupt: dict[str, list[float]] = {}
    for s in DABLIB:
        if s.mode == "abrupt":
            abrupt.setdefault(s.fault, []).append(s.strength)
    assert {k for k, v in abrupt.items() if v == [0.75]} == {"f2", "f11", "f15", "f17"}
    assert {f"f{i}" for i in range(1, 20)} - set(abrupt) == {"f3", "f4", "f5", "f6", "f9"}
    assert all(v in ([0.75], [0.25, 0.5, 0.75]) for v in abrupt.values())


def test_scenarios_agree_with_the_simulators_fault_table():
    for kind, d in DAMADICS_FAULTS.items():
        mine = [s for s in STEP1_SCENARIOS if s.fault == kind]
        assert tuple(s.strength for s in mine if s.mode == "abrupt") == d.benchmark_abrupt
        inc = [s.t_fd for s in mine if s.mode == "incipient"]
        assert inc == ([] if d.benchmark_ramp_s is None else [d.benchmark_ramp_s])


def test_scenarios_agree_with_the_fault_csv():
    rows = list(csv.DictReader(_doc("faults_f1_f19.csv").open()))
    assert len(rows) == 19
    names = {"S": 0.25, "M": 0.5, "B": 0.75}
    for row in rows:
        mine = [s for s in STEP1_SCENARIOS if s.fault == row["fault"]]
        spec = row["benchmark_abrupt_S_M_B"]
        want = [] if spec == "no" else [names[w] for w in spec.replace(" only", "").split()]
        assert [s.strength for s in mine if s.mode == "abrupt"] == want, row["fault"]
        inc = [s for s in mine if s.mode == "incipient"]
        assert len(inc) == (row["benchmark_incipient"] == "yes"), row["fault"]
        if inc:
            assert inc[0].t_fd == float(row["incipient_development_time_s"])
        direction = -1 if row["direction_fixed_for_benchmark"] == "-" else 1
        assert all(s.actuator_fault().effective_direction == direction for s in mine)


def test_dgen_mask_code_and_sine_values():
    text = _doc("DABLib/DABLib.mdl").read_text(errors="replace")
    whole = text[text.index('Name\t\t      "DGen"') :]
    dgen = whole[: whole.index("Fault Selector")]
    code = "".join(re.findall(r'"((?:[^"\\]|\\.)*)"', dgen[dgen.index("MaskInitialization") :]))
    code = code.replace("\\n", "\n")
    assert "FFrom = 900" in code and "FMFS=0.25*FType" in code
    assert re.search(r"case \{2, 3, 5, 6, 9, 11, 18\}\s*FFDT = 3600\*24", code)
    assert re.search(r"case \{4, 17\}\s*FFDT = 3600;", code)
    assert re.search(r"case \{13\}\s*FFDT = 60\*15", code)
    assert re.search(r"case \{12, 14, 19\}\s*FSD = -1", code)
    sines = re.findall(r'MaskValueString\s+"([^"]+)"', dgen)
    assert sines[1:4] == ["0.25|0.01|0.5", "175000|0.1|3500000", "26000|1/pi|2600000"]
    assert dgen.count("Units\t\t      Hertz") == 3
    assert re.search(r'"Water temperature\\n\[C\]\\n"[^{}]{0,200}?Value\s+"43"', whole[:30000])
    for sig, (a, f, c) in zip(
        (DGEN_CV, DGEN_P1_PA, DGEN_P2_PA),
        ((0.25, 0.01, 0.5), (175e3, 0.1, 3.5e6), (26e3, 1 / np.pi, 2.6e6)),
        strict=True,
    ):
        assert (sig.amplitude, sig.frequency_hz, sig.offset) == pytest.approx((a, f, c))


def test_zones_follow_the_definitions_rule():
    hor = {s.label: s.zones.t_hor for s in STEP1_SCENARIOS}
    assert hor["f16-abrupt-0.5"] == 1500.0
    assert hor["f13-incipient-1"] == 2400.0  # Benchmark Definition Table 1: short
    assert hor["f17-incipient-1"] == 5100.0  # medium
    assert hor["f18-incipient-1"] == 900.0 + 86400.0 + 600.0  # DGen's day-long ramp
    assert all(s.zones.t_on == 300.0 and s.zones.t_from == 900.0 for s in STEP1_SCENARIOS)


def test_actuator_fault_develops_as_fgen():
    f = find_scenario("f4-incipient").actuator_fault()
    assert f.strength_at([899.0, 900.0, 2700.0, 4500.0, 9000.0]).tolist() == [
        0.0,
        0.0,
        0.5,
        1.0,
        1.0,
    ]
    g = find_scenario("f19-abrupt-0.25").actuator_fault()
    assert g.start_s == 900.0 and g.effective_direction == -1


def test_dgen_signals():
    t = np.arange(0.0, 200.0, 0.25)
    cv, p1, p2, t1 = dgen_inputs(t)
    assert cv.min() == pytest.approx(0.25) and cv.max() == pytest.approx(0.75)
    assert np.argmax(cv[:400]) == 100  # a quarter period of 100 s at 25 s
    assert p1.max() == pytest.approx(3.675e6, rel=1e-6)
    assert p2[0] == 2.6e6 and t1 == 43.0
    assert np.sin(2 * t) == pytest.approx((p2 - 2.6e6) / 26e3)


def test_find_scenario():
    assert find_scenario("F16-Abrupt-0.5").label == "f16-abrupt-0.5"
    assert find_scenario("f18-incipient").mode == "incipient"
    with pytest.raises(ParameterError, match=r"f16-abrupt-0\.5"):
        find_scenario("f3-abrupt-0.5")


def test_a3_signals_are_dgens_own():
    t = np.arange(0.0, 300.0, 0.25)
    for a, b in zip(dgen_inputs(t, "A3"), dgen_inputs(t), strict=True):
        np.testing.assert_array_equal(a, b)
    assert DGEN_SIGNALS["A3"].p1_pa == DGEN_P1_PA


@pytest.mark.parametrize("act", ["A1", "A2"])
def test_a1_a2_signals_keep_dgens_shape_at_their_operating_point(act):
    sig = DGEN_SIGNALS[act]
    assert sig.cv == DGEN_CV  # the same CV cycle
    # the drop across the valve is A1's design drop (process specification, Table 1)
    assert sig.p1_pa.offset - sig.p2_pa.offset == pytest.approx(50e3)
    # the swings keep their size relative to the drop, at DGen's frequencies
    a3_drop = DGEN_P1_PA.offset - DGEN_P2_PA.offset
    assert sig.p1_pa.amplitude / 50e3 == pytest.approx(DGEN_P1_PA.amplitude / a3_drop)
    assert sig.p2_pa.amplitude / 50e3 == pytest.approx(DGEN_P2_PA.amplitude / a3_drop)
    assert sig.p1_pa.frequency_hz == DGEN_P1_PA.frequency_hz
    assert sig.p2_pa.frequency_hz == DGEN_P2_PA.frequency_hz


@pytest.mark.parametrize("act", ["A1", "A2", "A3"])
def test_test_signals_stay_inside_the_transducer_ranges(act):
    p = ACTUATORS[act]
    t = np.arange(0.0, 2000.0, 0.25)
    cv, p1, p2, t1 = dgen_inputs(t, act)
    assert 0.0 < cv.min() and cv.max() < 1.0
    for x in (p1, p2):
        assert 0.0 < x.min() and x.max() < 0.95 * p.pressure_range_pa
    assert 0.0 < t1 < p.temperature_range_degc
    assert np.all(p1 - p2 > 0.0)
    # and so do the readings of the healthy actuator, and A1's and A2's flow (DGen's own
    # signals open A3 far enough that its 40 t/h flow reading saturates in the open half)
    rec = dgen_record(1500, actuator=act, rng=np.random.default_rng(0))
    late = rec.time_s >= 300.0
    for name in ("p1", "p2") if act == "A3" else ("p1", "p2", "flow"):
        r = getattr(rec, name)[late]
        assert 0.0 < r.min() and r.max() < 0.99, (act, name)
    # the stem strokes over DGen's cycle
    assert np.ptp(rec.x_true[late]) > 0.4


def test_dgen_inputs_names_a_bad_actuator():
    with pytest.raises(ParameterError, match="actuator"):
        dgen_inputs([0.0], "A4")
