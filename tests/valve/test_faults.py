"""The fault table: entries, FaultSpec, parse_fault, and that a kind is one entry."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.cli import main
from valvewatch.evaluation import fault_label
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import (
    FAULT_KINDS,
    PAPER_MODEL,
    FaultKind,
    FaultSpec,
    ValveParams,
    _faults,
    actuator_models,
    fault_kind,
    fault_kinds,
    parse_fault,
    register_actuator_model,
    register_fault_kind,
    simulate,
)


@pytest.fixture
def scratch_table(monkeypatch):
    """Registrations made in a test are undone after it."""
    monkeypatch.setattr(_faults, "_MODELS", dict(_faults._MODELS))
    monkeypatch.setattr(_faults, "_KINDS", dict(_faults._KINDS))
    monkeypatch.setattr(_faults, "_SPELLINGS", dict(_faults._SPELLINGS))


def _kind(**kw):
    base = dict(
        name="k",
        model=PAPER_MODEL,
        summary="s",
        unit="u",
        expected="anything",
        accepts=lambda v: True,
        label=lambda v, p: f"k {v:g}",
        channel="demand",
        amount=lambda v, p: v,
    )
    base.update(kw)
    return FaultKind(**base)


def test_every_paper_kind_is_a_complete_entry():
    channels = actuator_models()[PAPER_MODEL]
    kinds = fault_kinds(PAPER_MODEL)
    assert FAULT_KINDS == tuple(k.name for k in kinds)
    assert {"friction", "pressure_offset"} <= set(FAULT_KINDS)
    for k in kinds:
        assert k.model == PAPER_MODEL and k.channel in channels
        assert k.summary and k.unit and k.expected
        assert fault_kind(k.name) is k
        for alias in k.aliases:
            assert fault_kind(alias) is k


def test_labels_come_from_the_table_and_fault_label_is_describe():
    p = ValveParams(friction=0.04)
    f = FaultSpec("friction", 0.1)
    assert f.describe() == "friction 10 %"
    assert f.describe(p) == "friction 4 % -> 10 %"
    assert fault_label(f, p) == f.describe(p)
    assert fault_label(FaultSpec("friction", 0.06)) == "friction 5 % -> 6 %"
    g = FaultSpec("pressure_offset", -5.0, start_sample=100, ramp_samples=50)
    assert g.describe() == "-5 kPa input offset (ramp over 50 samples) from sample 100"
    assert fault_label(g) == g.describe()


def test_sizes_are_checked_by_the_kinds_entry():
    with pytest.raises(ParameterError, match="'kind' parameter of FaultSpec"):
        FaultSpec("leak", 1.0)
    with pytest.raises(ParameterError, match="friction fraction"):
        FaultSpec("friction", 1.0)
    with pytest.raises(ParameterError, match="finite"):
        FaultSpec("pressure_offset", float("nan"))
    with pytest.raises(ParameterError, match="'kind'"):
        FaultSpec("offset", -5.0)  # an alias is a command-line spelling, not a kind


def test_parse_fault():
    assert parse_fault("friction:0.1") == FaultSpec("friction", 0.1)
    assert parse_fault("offset:-5:100:50") == FaultSpec("pressure_offset", -5.0, 100, 50)
    assert parse_fault("pressure_offset:-5:60", dt=0.1) == FaultSpec("pressure_offset", -5, 600)
    assert parse_fault("friction:0.1:1.25:2", dt=0.5) == FaultSpec("friction", 0.1, 2, 4)
    for text, match in [
        ("friction", "KIND:SIZE"),
        ("friction:0.1:1:2:3", "KIND:SIZE"),
        ("leak:1", "unknown fault kind 'leak'; expected one of f1, f2, "),
        ("friction:x", "numbers"),
        ("friction:1.2", "friction fraction"),
        ("friction:inf", "friction fraction"),
        ("offset:-5:-1", "START and RAMP"),
        ("offset:-5:2.5", "whole samples"),
    ]:
        with pytest.raises(ParameterError, match=match):
            parse_fault(text)
    with pytest.raises(ParameterError, match="expected one of friction, pressure_offset, sensor"):
        parse_fault("leak:1", model=PAPER_MODEL)


def test_a_kind_on_an_existing_channel_needs_no_simulator_change(scratch_table):
    # a pressure offset given in percent of the input span: one table entry, nothing else
    register_fault_kind(
        _kind(name="offset_pct", amount=lambda v, p: v / 100.0, label=lambda v, p: f"{v:+g} %")
    )
    u = band_limited_uniform(400, rng=2)
    a = simulate(u, faults=[FaultSpec("offset_pct", -10.0, 50, 20)])
    b = simulate(u, faults=[FaultSpec("pressure_offset", -8.0, 50, 20)])  # 10 % of 80 kPa
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)
    assert not np.allclose(a, simulate(u))
    assert parse_fault("offset_pct:-10").describe() == "-10 %"
    with pytest.raises(ParameterError, match="'demand' channel"):
        simulate(u, faults=[FaultSpec("offset_pct", -1.0), FaultSpec("pressure_offset", -1.0)])


def test_a_second_model_registers_its_own_kinds(scratch_table):
    register_actuator_model("bench", ("b1", "b2"))
    register_fault_kind(
        _kind(name="b1", model="bench", channel="b1", accepts=lambda v: 0 <= v <= 1)
    )
    assert [k.name for k in fault_kinds("bench")] == ["b1"]
    assert "b1" not in [k.name for k in fault_kinds(PAPER_MODEL)]
    with pytest.raises(ParameterError, match="'value'"):
        FaultSpec("b1", 1.5)
    with pytest.raises(ParameterError, match="belongs to the 'bench' actuator model"):
        simulate(np.full(10, 0.5), faults=[FaultSpec("b1", 0.5)])
    with pytest.raises(ParameterError, match="belongs to the 'bench'"):
        parse_fault("b1:0.5", model=PAPER_MODEL)
    assert parse_fault("b1:0.5", model="bench") == FaultSpec("b1", 0.5)


def test_registration_is_checked(scratch_table):
    with pytest.raises(ParameterError, match="not registered"):
        register_fault_kind(_kind(model="nope"))
    with pytest.raises(ParameterError, match="channel 'nope'"):
        register_fault_kind(_kind(channel="nope"))
    with pytest.raises(ParameterError, match="already taken"):
        register_fault_kind(_kind(name="friction"))
    with pytest.raises(ParameterError, match="already taken"):
        register_fault_kind(_kind(aliases=("offset",)))
    with pytest.raises(ParameterError, match="already registered"):
        register_actuator_model(PAPER_MODEL, ("x",))
    with pytest.raises(ParameterError, match="distinct"):
        register_actuator_model("m", ("x", "x"))
    with pytest.raises(ParameterError, match="'model' parameter"):
        fault_kinds("nope")


def test_cli_fault_choices_come_from_the_table(scratch_table, capsys, tmp_path):
    register_fault_kind(_kind(name="offset_pct", summary="offset in percent of the span"))
    assert main(["simulate", "--help"]) == 0
    help_text = " ".join(capsys.readouterr().out.split())
    for k in fault_kinds(PAPER_MODEL):
        assert k.name in help_text
    assert "offset_pct: offset in percent of the span" in help_text
    out = tmp_path / "x.csv"
    assert main(["simulate", "--out", str(out), "--samples", "50", "--fault", "bogus:1"]) == 2
    assert "unknown fault kind 'bogus'" in capsys.readouterr().err
    assert not out.exists()


def test_sensor_bias_shifts_the_reading_not_the_stem():
    u = band_limited_uniform(600, rng=4)
    healthy = simulate(u)
    k = np.arange(600)
    abrupt = simulate(u, faults=[FaultSpec("sensor_bias", 0.02, start_sample=100)])
    np.testing.assert_allclose(abrupt - healthy, np.where(k >= 100, 0.02, 0.0), rtol=0, atol=1e-15)
    ramped = simulate(u, faults=[FaultSpec("sensor_bias", -0.03, 100, 200)])
    schedule = -0.03 * np.clip((k - 100 + 1) / 200, 0, 1) * (k >= 100)
    np.testing.assert_allclose(ramped - healthy, schedule, rtol=0, atol=1e-15)
    # a reading beyond the travel stop is a measurement, not clipped; the ADC clips it
    top = simulate(np.ones(20), y0=1.0, faults=[FaultSpec("sensor_bias", 0.01)])
    np.testing.assert_allclose(top, 1.01)
    assert np.all(simulate(np.ones(20), faults=[FaultSpec("sensor_bias", 0.01)], adc_bits=8) == 1)
    # with another fault: the stem follows the other fault alone
    both = [FaultSpec("friction", 0.1, 50), FaultSpec("sensor_bias", 0.02)]
    np.testing.assert_allclose(
        simulate(u, faults=both) - simulate(u, faults=both[:1]), 0.02, rtol=0, atol=1e-15
    )
    assert FaultSpec("sensor_bias", 0.02).describe() == "position sensor bias +2 % of stroke"
    assert parse_fault("bias:-0.01:5") == FaultSpec("sensor_bias", -0.01, 5)
    with pytest.raises(ParameterError, match="bias in"):
        FaultSpec("sensor_bias", 1.0)


def test_sensor_bias_from_the_command_line(tmp_path):
    out = tmp_path / "b.csv"
    args = ["simulate", "--out", str(out), "--samples", "300", "--seed", "5"]
    assert main([*args, "--fault", "sensor_bias:0.02:100"]) == 0
    import pandas as pd

    df = pd.read_csv(out)
    u = (df.pressure_kpa.to_numpy() - 20) / 80
    expected = simulate(u, faults=[FaultSpec("sensor_bias", 0.02, 100)])
    np.testing.assert_allclose(df.position, expected, atol=1e-12)


def test_the_damadics_faults_are_in_the_table_and_only_for_their_model():
    from valvewatch.valve import DAMADICS_MODEL, actuator_fault, parse_fault
    from valvewatch.valve.damadics import DAMADICS_FAULT_KINDS

    kinds = [k.name for k in fault_kinds(DAMADICS_MODEL)]
    assert kinds == list(DAMADICS_FAULT_KINDS) and kinds[:19] == [f"f{i}" for i in range(1, 20)]
    spec = parse_fault("f16:0.5:900:600", model=DAMADICS_MODEL)
    assert (spec.kind, spec.value, spec.start_sample, spec.ramp_samples) == ("f16", 0.5, 900, 600)
    assert "positioner supply pressure drop" in spec.describe()
    with pytest.raises(ParameterError, match="strength in"):
        FaultSpec("f1", 1.5)
    with pytest.raises(ParameterError, match="belongs to the 'damadics' actuator model"):
        simulate(np.full(10, 0.5), faults=[FaultSpec("f16", 0.5)])
    fault = actuator_fault(spec, dt=1.0)
    assert (fault.mode, fault.start_s, fault.ramp_s, fault.strength) == (
        "incipient", 900.0, 600.0, 0.5,
    )  # fmt: skip
    assert actuator_fault(FaultSpec("f1", 0.25, 30), dt=0.5).start_s == 15.0
