"""Model files are checked field by field, and for size and kind, before anything uses them.

Each damaged file is refused with one :class:`ModelFileError` that names the file and
the field (a JSON path); a random damage of one field either is refused so or leaves
a model whose predictions are finite.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from valvewatch._errors import ModelFileError, ParameterError
from valvewatch.cli import main
from valvewatch.cli._common import read_options
from valvewatch.detection import rule_from_config
from valvewatch.model import MAX_MODEL_BYTES, NarxPredictor, ValveModel, load_model, model_from_dict

DATA = Path(__file__).parent / "data"
GOOD = DATA / "model_v1_with_notes.json"
MAPPED = DATA / "model_v3_mapped.json"


@pytest.fixture(scope="module")
def good_doc() -> dict[str, Any]:
    doc: dict[str, Any] = json.loads(GOOD.read_text(encoding="utf-8"))
    return doc


@pytest.fixture(scope="module")
def mapped_doc() -> dict[str, Any]:
    doc: dict[str, Any] = json.loads(MAPPED.read_text(encoding="utf-8"))
    return doc


def _write(tmp_path: Path, doc: Any, name: str = "bad.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc), encoding="utf-8")  # NaN and Infinity are written as such
    return p


def _set(doc: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    node = out
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return out


CASES = [
    (("detector", "threshold"), float("nan"), "detector.threshold"),
    (("detector", "threshold"), -0.5, "detector.threshold"),
    (("detector", "threshold"), 0.0, "detector.threshold"),
    (("detector", "threshold"), "0.02", "detector.threshold"),
    (("detector", "window"), 1.5, "detector.window"),
    (("detector", "scale"), [float("inf"), 0.0], "detector.scale"),
    (("scaling", "x_scale", 0), 1e-320, "scaling.x_scale[0]"),
    (("scaling", "x_scale", 1), 0.0, "scaling.x_scale[1]"),
    (("scaling", "x_scale", 1), -1.0, "scaling.x_scale[1]"),
    (("scaling", "x_scale", 0), float("inf"), "scaling.x_scale[0]"),
    (("scaling", "x_offset", 0), float("nan"), "scaling.x_offset[0]"),
    (("scaling", "y_low"), "low", "scaling.y_low"),
    (("weights", "bias"), None, "weights.bias"),
    (("weights", "linear"), "1,2", "weights.linear"),
    (("weights", "linear", 0), [1.0], "weights.linear[0]"),
    (("weights", "sigmoid_in", 1, 0), 1e300, "weights.sigmoid_in[1][0]"),
    (("orders", "na"), "1", "orders.na"),
    (("orders", "na"), True, "orders.na"),
    (("n_sigmoids",), 2.0, "n_sigmoids"),
    (("cv_curve", 0, 1), float("nan"), "cv_curve[0][1]"),
    (("training", "n_train"), "900", "training.n_train"),
    (("training", "dt"), float("nan"), "training.dt"),
    (("training", "stable"), 1, "training.stable"),
    (("analysis", "rows", 0, "share"), 7.0, "analysis.rows[0].share"),
    (("analysis", "explained"), [], "analysis.explained"),
    (("estimator", "max_iter"), -3, "estimator.max_iter"),
    (("estimator", "cv_tol"), {"a": 1}, "estimator.cv_tol"),
]


@pytest.mark.parametrize(("path", "value", "field"), CASES, ids=[c[2] for c in CASES])
def test_a_bad_field_is_refused_by_name(
    good_doc: dict[str, Any], tmp_path: Path, path: tuple[Any, ...], value: Any, field: str
) -> None:
    p = _write(tmp_path, _set(good_doc, path, value))
    with pytest.raises(ModelFileError) as info:
        load_model(p)
    msg = str(info.value)
    assert msg.startswith(f"{p}: ") and f"'{field}" in msg and "\n" not in msg


MAPPED_CASES = [
    (("data", "read_options", "input_range"), [5.0, 5.0], "data.read_options.input_range"),
    (("data", "read_options", "input_range"), [0, float("nan")], "data.read_options.input_range"),
    (("data", "read_options", "dt"), 0.0, "data.read_options.dt"),
    (("data", "read_options", "input_col"), None, "data.read_options.input_col"),
    (("data", "read_options", "missing_values"), "NA", "data.read_options.missing_values"),
    (("data", "read_options", "extra"), 1, "data.read_options.extra"),
    (("data", "train", "samples"), -1, "data.train.samples"),
    (("data", "input_name"), 7, "data.input_name"),
    (("data",), [], "data"),
    (("members",), {}, "members"),
]


@pytest.mark.parametrize(("path", "value", "field"), MAPPED_CASES, ids=[c[2] for c in MAPPED_CASES])
def test_a_bad_mapping_field_is_refused_by_name(
    mapped_doc: dict[str, Any], tmp_path: Path, path: tuple[Any, ...], value: Any, field: str
) -> None:
    p = _write(tmp_path, _set(mapped_doc, path, value))
    with pytest.raises(ModelFileError) as info:
        load_model(p)
    assert str(info.value).startswith(f"{p}: ") and f"'{field}" in str(info.value)


def test_the_good_file_loads(good_doc: dict[str, Any], tmp_path: Path) -> None:
    vm = ValveModel.load(_write(tmp_path, good_doc))
    assert math.isfinite(vm.detector["threshold"]) and vm.detector["threshold"] > 0


def test_deeply_nested_json_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "deep.json"
    p.write_text("[" * 100000, encoding="utf-8")
    with pytest.raises(ModelFileError, match="nested too deeply"):
        load_model(p)
    doc = {"format": "valvewatch-narx", "format_version": 1, "orders": [[[[]]]]}
    with pytest.raises(ModelFileError, match="'orders'"):
        load_model(_write(tmp_path, doc))


def test_a_fifo_is_refused_without_opening_it(tmp_path: Path) -> None:
    p = tmp_path / "fifo.json"
    os.mkfifo(p)
    with pytest.raises(ModelFileError, match="not a regular file"):
        load_model(p)  # would block forever if it were opened


def test_a_device_is_refused() -> None:
    with pytest.raises(ModelFileError, match="not a regular file"):
        load_model("/dev/zero")


def test_a_file_over_the_limit_is_refused_before_reading(tmp_path: Path) -> None:
    p = tmp_path / "big.json"
    with open(p, "wb") as fh:  # sparse: 500 MB that take no disk space
        fh.truncate(500 * 10**6)
    with pytest.raises(ModelFileError, match="larger than the 64 MiB"):
        load_model(p)
    with open(p, "wb") as fh:
        fh.truncate(MAX_MODEL_BYTES + 1)
    with pytest.raises(ModelFileError, match="larger than"):
        load_model(p)


def test_not_utf8_and_not_json(tmp_path: Path) -> None:
    p = tmp_path / "bin.json"
    p.write_bytes(b"\xff\xfe\x00junk")
    with pytest.raises(ModelFileError, match="UTF-8"):
        load_model(p)
    p.write_text("{", encoding="utf-8")
    with pytest.raises(ModelFileError, match="invalid JSON"):
        load_model(p)


def test_detect_says_one_line_and_exits_2(
    good_doc: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _write(tmp_path, _set(good_doc, ("detector", "threshold"), float("nan")))
    data = tmp_path / "d.csv"
    data.write_text("time_s,pressure_kpa,position\n0,50,0.5\n", encoding="utf-8")
    for model, field in ((str(bad), "'detector.threshold'"), ("/dev/zero", "not a regular file")):
        assert main(["detect", model, str(data)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and model in err and field in err


def test_model_info_refuses_a_bad_file(
    good_doc: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _write(tmp_path, _set(good_doc, ("scaling", "x_scale", 0), 1e-320))
    assert main(["model-info", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scaling.x_scale[0]" in err


# ---------------------------------------------------------------- property test
def _leaves(x: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(x, dict):
        out = [path] if path else []
        for k, v in x.items():
            out += _leaves(v, (*path, k))
        return out
    if isinstance(x, list):
        out = [path]
        for i, v in enumerate(x):
            out += _leaves(v, (*path, i))
        return out
    return [path]


_VALUES = st.one_of(
    st.sampled_from(
        [
            float("nan"),
            float("inf"),
            -float("inf"),
            0.0,
            -1.0,
            1e-320,
            1e308,
            -1e308,
            1e9,
            -1,
            0,
            10**30,
            True,
            False,
            None,
            "",
            "x",
            [],
            {},
            [1.0],
            [[0.5]],
            {"a": 1},
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**12), 10**12),
    st.text(max_size=5),
)


@pytest.fixture(scope="module", params=["notes", "mapped"])
def damaged(
    request: pytest.FixtureRequest, good_doc: dict[str, Any], mapped_doc: dict[str, Any]
) -> tuple[dict[str, Any], list[tuple[Any, ...]]]:
    doc = good_doc if request.param == "notes" else mapped_doc
    return doc, _leaves(doc)


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
@pytest.mark.slow
def test_one_damaged_field_is_refused_or_harmless(
    damaged: tuple[dict[str, Any], list[tuple[Any, ...]]], data: st.DataObject
) -> None:
    good, leaves = damaged
    path = data.draw(st.sampled_from(leaves))
    value = data.draw(_VALUES)
    doc = _set(good, path, value)
    try:
        m = model_from_dict(json.loads(json.dumps(doc)), "m.json")
        vm = ValveModel.from_dict(json.loads(json.dumps(doc)), "m.json")
    except ModelFileError as exc:
        assert str(exc).startswith("m.json: ") and "\n" not in str(exc)
        return
    u = np.linspace(0.0, 1.0, 400)
    u = 0.5 + 0.5 * np.sin(u * 40)
    assert np.all(np.isfinite(m.predict(u))), (path, value)
    assert np.all(np.isfinite(m.predict(u, u, mode="one-step"))), (path, value)
    if vm.data_mapping is not None:  # the options a command reads records with
        try:
            opts = read_options(argparse.Namespace(), dict(vm.data_mapping.read_options))
        except ModelFileError as exc:
            assert "data.read_options." in str(exc)
        else:
            assert opts.dt is not None and opts.dt > 0
    if isinstance(vm.detector, dict) and vm.detector.get("rule") == "one-class":
        try:
            rule, window, _ = rule_from_config(vm.detector)
        except (ModelFileError, ParameterError):
            return
        assert math.isfinite(rule.threshold_) and rule.threshold_ > 0 and window >= 2


def test_narx_predictor_load_is_load_model(tmp_path: Path) -> None:
    m = NarxPredictor.load(GOOD)
    assert isinstance(m, NarxPredictor)
    u = np.linspace(0.2, 0.8, 100)
    np.testing.assert_array_equal(m.predict(u), load_model(GOOD).predict(u))
    with pytest.raises(ModelFileError, match="no such model file"):
        NarxPredictor.load(tmp_path / "none.json")
