"""A3's parameters, constant by constant, against the blocks of the DABLib library file."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from valvewatch.valve.damadics import A3

_DEFAULT = Path(__file__).resolve().parents[3] / ".." / "shared" / "data"


@pytest.fixture(scope="module")
def blocks() -> dict[str, list[dict[str, str]]]:
    """DABLib.mdl's blocks by name: each block's parameters (continuation lines joined)."""
    root = Path(os.environ.get("VALVEWATCH_SHARED_DATA", str(_DEFAULT)))
    path = root / "damadics-benchmark" / "DABLib" / "DABLib.mdl"
    if not path.is_file():
        pytest.skip("the DABLib library file (DABLib.mdl) is not in the shared data folder")
    text = re.sub(r'"\s*\n\s*"', "", path.read_text(errors="replace"))
    out: dict[str, list[dict[str, str]]] = {}
    for part in text.split("Block {")[1:]:
        part = re.split(r"System \{|Line \{|Annotation \{", part)[0]
        found = re.findall(r'^\s*(\w+)\s+(?:"((?:[^"\\]|\\.)*)"|(\S+))\s*$', part, re.M)
        params = {k: q or bare for k, q, bare in found}
        if "Name" in params:
            out.setdefault(params["Name"].replace("\\n", " ").strip(), []).append(params)
    return out


def _one(blocks: dict[str, list[dict[str, str]]], name: str, key: str) -> str:
    values = {b[key] for b in blocks[name] if key in b}
    assert len(values) == 1, (name, key, values)
    return values.pop()


# (block name in DABLib's CoreAct / Act, its parameter, A3's field, factor to the field's unit)
_CONSTANTS = [
    ("Diaphragm area  [m^2]", "Value", "diaphragm_area_m2", 1.0),
    ("spring +diaphragm  constant  [N/m]", "Gain", "spring_n_per_m", 1.0),
    ("Initial spring  compression [m] 25%of stroke1", "Value", "spring_preload_m", 1.0),
    ("mass  [kg]1", "Value", "moving_mass_kg", 1.0),
    ("Coefficient of  viscous friction 20.500[Ns/m]", "Value", "viscous_n_s_per_m", 1.0),
    ("Nominal higher  bump [m]", "Value", "stroke_m", 1.0),
    ("Vo [m^3]", "Value", "dead_volume_m3", 1.0),
    ("To [K]", "Value", "air_temperature_k", 1.0),
    ("Polytropic index", "Value", "polytropic_index", 1.0),
    ("Scalling  factor", "Gain", "air_flow_coefficient", 1.0),
    ("Minimal positioner  supply pressure =120000Pa", "Threshold", "min_supply_pa", 1.0),
    ("patm [Pa]", "Value", "atmospheric_pa", 1.0),
    ("Controller Gain factor  nominal kp =100", "Gain", "positioner_gain", 1.0),
    ("Air supply  pressure Pz in [Pa]", "Value", "supply_pa", 1.0),
    ("Valve Kv n=5", "Value", "kv", 1.0),
    ("Valve plug diameter  in [mm]", "Value", "plug_diameter_m", 1e-3),
    ("Valve Kv", "Value", "bypass_kv", 1.0),
]


@pytest.mark.parametrize(("name", "key", "field", "factor"), _CONSTANTS)
def test_a3_constant_is_the_librarys(blocks, name, key, field, factor):
    assert float(_one(blocks, name, key)) * factor == pytest.approx(getattr(A3, field))


def test_the_positioner_controller_is_held_every_35_ms(blocks):
    # the P controller's hold; the others are the data generators' 1 s output holds
    held = sorted(float(b["SampleTime"]) for b in blocks["Zero-Order Hold"])
    assert held[0] == A3.positioner_period_s and set(held[1:]) == {1.0}


def test_set_point_filter_is_two_lags_of_0_3_s(blocks):
    assert [b["Denominator"] for b in blocks["I order lag"]] == ["[0.30 1]"]
    assert [b["Denominator"] for b in blocks["I order lag1"]] == ["[0.30 1]"]
    assert A3.setpoint_filter_s == 0.30


def test_the_booster_adds_no_gain_and_no_filter_or_delay_is_in_the_loop(blocks):
    # the positioner's only gain is the controller's 100 (the specification's Table 4
    # lists kp 40; the library, tuned on A3, has 100 and a booster of gain 1)
    assert _one(blocks, "Booster Gain factor", "Gain") == "1"
    types = {b.get("BlockType") for group in blocks.values() for b in group}
    assert "TransportDelay" not in types and "VariableTransportDelay" not in types
    # the sensors are a gain, the fault, noise and a clip: no lag on X'
    lags = [n for n, g in blocks.items() for b in g if b.get("BlockType") == "TransferFcn"]
    assert sorted(lags) == ["I order lag", "I order lag1"]


def test_example_ii_runs_the_actuator_without_noise():
    root = Path(os.environ.get("VALVEWATCH_SHARED_DATA", str(_DEFAULT)))
    path = root / "damadics-benchmark" / "DABLib" / "ModelValidation_ExampleII.mdl"
    if not path.is_file():
        pytest.skip("DABLib's Example II (ModelValidation_ExampleII.mdl) is not here")
    text = path.read_text(errors="replace")
    act = text[text.index('Name\t\t      "Act"') :][:400]
    assert re.search(r"Dist\s+off", act)  # 'Disable disturbances' ticked
    assert 'FixedStep\t\t  "0.0025"' in text and "Solver\t\t  ode4" in text
    # the record's CV and X are in percent, the flow over 40 t/h, the pressures in kPa
    gains = re.findall(r'Gain\s+"([^"]+)"', text)
    assert sorted(gains) == ["1/100", "1/100", "1/40", "1000", "1000"]
