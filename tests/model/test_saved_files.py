"""Model files written by earlier releases still load and predict bit for bit.

``data/model_v1_single.json`` (format version 1: one network, na=2, nb=2,
n_du=1, 3 sigmoids, with an analysis table) and ``data/model_v2_ensemble.json``
(format version 2: an ensemble of two members) were written by the code of
format version 2 before the model package was restructured;
``data/model_v1_with_notes.json`` (format version 1, one network of 2 sigmoids)
was written by ``valvewatch train`` of the restructured package, before the data
mapping had a section of its own: its training summary holds the columns and unit
maps as free-form notes, and it has a calibrated one-class detector;
``data/model_v3_mapped.json`` (format version 3) was written by ``valvewatch train``
with the data mapping section (DAMADICS-like columns in %, ranges 0..100);
``data/predictions.json`` holds what those models predicted then on a fixed
input (free-run on two rows from given initial states, and one-step).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from valvewatch.model import NarxPredictor, ValveModel, load_model

DATA = Path(__file__).parent / "data"
FILES = {
    "single": "model_v1_single.json",
    "ensemble": "model_v2_ensemble.json",
    "notes": "model_v1_with_notes.json",
    "mapped": "model_v3_mapped.json",
}


@pytest.fixture(scope="module")
def expected() -> dict[str, list[float]]:
    with open(DATA / "predictions.json", encoding="utf-8") as fh:
        out: dict[str, list[float]] = json.load(fh)
    return out


@pytest.mark.parametrize("name", sorted(FILES))
def test_old_file_predicts_bit_for_bit(name: str, expected: dict[str, list[float]]) -> None:
    m = load_model(DATA / FILES[name])
    assert isinstance(m, NarxPredictor)
    u = np.array(expected["u"])
    y0 = np.array([[v] * m.max_lag_ for v in expected["y_init"]])
    np.testing.assert_array_equal(m.predict(u, y_init=y0), np.array(expected[f"{name}_free_run"]))
    yos = np.array(expected["y_one_step"])
    np.testing.assert_array_equal(
        m.predict(u[0], yos, mode="one-step"), np.array(expected[f"{name}_one_step"])
    )


def test_old_files_keep_their_structure() -> None:
    single = load_model(DATA / FILES["single"])
    ens = load_model(DATA / FILES["ensemble"])
    assert single.members_.shape[0] == 1 and ens.members_.shape[0] == 2
    assert (single.orders_.na, single.orders_.nb, single.orders_.n_du) == (2, 2, 1)
    assert single.n_sigmoids_ == 3 and ens.n_sigmoids_ == 4
    assert single.analysis_ is not None and ens.analysis_ is None


def test_resaved_old_file_predicts_the_same(tmp_path: Path) -> None:
    for name in FILES.values():
        m = load_model(DATA / name)
        again = load_model(m.save(tmp_path / name))
        u = np.linspace(0.1, 0.9, 200)
        np.testing.assert_array_equal(again.predict(u), m.predict(u))
        np.testing.assert_array_equal(again.members_, m.members_)


def test_the_mapped_file_keeps_its_mapping() -> None:
    vm = ValveModel.load(DATA / FILES["mapped"])
    assert vm.data_mapping is not None
    ro = vm.data_mapping.read_options
    assert (ro["input_col"], ro["output_col"], ro["time_col"]) == (
        "LC74_20CV_pct",
        "LC74_20X_pct",
        "t_s",
    )
    assert ro["input_range"] == (0.0, 100.0) and ro["dt"] == 0.1
    assert ValveModel.load(DATA / FILES["notes"]).data_mapping is None
