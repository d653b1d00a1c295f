"""The model file's optional ``physical`` section: the healthy valve's physical fit.

Written only when the model has one, read back field for field, refused by name when
damaged; files without it (every older file) load with ``physical_fit_`` None.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from valvewatch._errors import ModelFileError
from valvewatch.diagnosis import PHYSICAL_FIT_VERSION, PhysicalFit, identify_valve
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import ValveModel, load_model, model_from_dict, model_to_dict
from valvewatch.model._sections import _PHYSICAL_FIELDS, _PHYSICAL_VERSIONS
from valvewatch.valve import ValveParams, simulate

DATA = Path(__file__).parent / "data"
MAPPED = DATA / "model_v3_mapped.json"
OLD = DATA / "model_v1_with_notes.json"


@pytest.fixture(scope="module")
def fit() -> PhysicalFit:
    u = band_limited_uniform(1500, rng=3)
    y = simulate(u, ValveParams(2.5, 0.7, 0.06), dt=0.1, noise_std=0.002, rng=4)
    return identify_valve(u, y, 0.1, rng=0)


@pytest.fixture(scope="module")
def doc(fit: PhysicalFit) -> dict[str, Any]:
    d: dict[str, Any] = json.loads(MAPPED.read_text(encoding="utf-8"))
    d["physical"] = fit.to_dict()
    return d


def test_the_section_declares_every_field_of_physical_fit(fit: PhysicalFit) -> None:
    assert set(_PHYSICAL_FIELDS) == set(fit.to_dict()) - {"kind", "version"}
    assert PHYSICAL_FIT_VERSION in _PHYSICAL_VERSIONS


def test_round_trip_keeps_the_fit_and_the_format_version(
    doc: dict[str, Any], fit: PhysicalFit, tmp_path: Path
) -> None:
    vm = ValveModel.from_dict(json.loads(json.dumps(doc)))
    assert PhysicalFit.from_dict(vm.physical_fit) == fit
    p = tmp_path / "m.json"
    vm.save(p)
    vagain = ValveModel.load(p)
    assert PhysicalFit.from_dict(vagain.physical_fit) == fit
    written = json.loads(p.read_text(encoding="utf-8"))
    assert written["format_version"] == doc["format_version"] == 3
    assert written["physical"] == fit.to_dict()


def test_old_files_load_without_it_and_are_written_without_it() -> None:
    for path in (OLD, MAPPED):
        m = load_model(path)
        vm = ValveModel.load(path)
        assert vm.physical_fit is None
        assert "physical" not in model_to_dict(m)


def _set(doc: dict[str, Any], key: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    out["physical"][key] = value
    return out


CASES = [
    ("friction", -0.01, "physical.friction"),
    ("friction", 0.7, "physical.friction"),
    ("friction", "0.05", "physical.friction"),
    ("stroke_time_s", 0.0, "physical.stroke_time_s"),
    ("time_constant_s", float("nan"), "physical.time_constant_s"),
    ("offset", 3.0, "physical.offset"),
    ("friction_se", -1.0, "physical.friction_se"),
    ("friction_interval", [0.06, 0.05], "physical.friction_interval"),
    ("offset_interval", [0.0], "physical.offset_interval"),
    ("residual_rms", 0.0, "physical.residual_rms"),
    ("n_samples", 1.5, "physical.n_samples"),
    ("n_samples", True, "physical.n_samples"),
    ("dt", 0.0, "physical.dt"),
    ("input_high_kpa", 10.0, "physical.input_low_kpa"),
    ("kind", "valve", "physical.kind"),
    ("version", 2, "physical.version"),
    ("colour", "red", "physical.colour"),
]


@pytest.mark.parametrize(("key", "value", "field"), CASES, ids=[f"{c[0]}={c[1]!r}" for c in CASES])
def test_a_bad_field_is_refused_by_name(
    doc: dict[str, Any], key: str, value: Any, field: str
) -> None:
    with pytest.raises(ModelFileError) as info:
        model_from_dict(json.loads(json.dumps(_set(doc, key, value))), "m.json")
    msg = str(info.value)
    assert msg.startswith("m.json: ") and f"'{field}'" in msg and "\n" not in msg


def test_a_missing_field_is_refused(doc: dict[str, Any]) -> None:
    bad = copy.deepcopy(doc)
    del bad["physical"]["offset_se"]
    with pytest.raises(ModelFileError, match=r"missing field 'physical\.offset_se'"):
        model_from_dict(bad, "m.json")
    bad["physical"] = [1, 2]
    with pytest.raises(ModelFileError, match="'physical'"):
        model_from_dict(bad, "m.json")


@settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    key=st.sampled_from(sorted(_PHYSICAL_FIELDS)),
    value=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(-(10**13), 10**13),
        st.sampled_from([None, True, "x", [], [0.1, 0.2], [0.2, 0.1], {"a": 1}]),
    ),
)
def test_what_the_reader_accepts_is_a_valid_physical_fit(
    doc: dict[str, Any], key: str, value: Any
) -> None:
    try:
        vm = ValveModel.from_dict(json.loads(json.dumps(_set(doc, key, value))), "m.json")
    except ModelFileError as exc:
        assert str(exc).startswith("m.json: ") and "\n" not in str(exc)
        return
    PhysicalFit.from_dict(vm.physical_fit)  # never refuses what the file reader passed
