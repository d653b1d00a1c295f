"""The data mapping a trained model stores, and a new record's extra inputs read with it."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError, ModelFileError, ParameterError
from valvewatch.data import Dataset, ExtraSignals, ReadOptions, read_dataset
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import ExtraInput, NarxPredictor, ValveModel
from valvewatch.pipeline import (
    data_mapping,
    extra_input_mapping,
    extra_inputs_for,
    mapped_read_options,
)


def test_the_mapping_holds_the_ranges_and_dt_in_effect_and_the_records_span(tmp_path):
    path = tmp_path / "r.csv"
    stamps = [f"2026-03-01T08:00:{s:02d}" for s in range(0, 60, 2)]
    rows = [f"{t},{20 + 2 * i},{i / 30:.4f}" for i, t in enumerate(stamps)]
    path.write_text("time,pressure_kpa,position\n" + "\n".join(rows) + "\n")
    opts = ReadOptions(time_col="time")
    ds = read_dataset(path, opts)
    m = data_mapping(ds, opts, "r.csv")
    ro = m.read_options
    assert ro["dt"] == 2.0 and ro["time_col"] == "time"  # found from the stamps
    assert ro["input_range"] == (ds.input_map.low, ds.input_map.high) == (20.0, 100.0)
    assert ro["output_range"] == (0.0, 1.0) and m.input_unit == "kPa"
    assert (m.input_name, m.output_name) == ("pressure_kpa", "position")
    t = m.train
    assert (t.file, t.samples, t.start_s, t.end_s) == ("r.csv", 30, 0.0, 60.0)
    assert (t.start_time, t.end_time) == ("2026-03-01T08:00:00", "2026-03-01T08:01:00")
    assert m.validation is None and m.extra_inputs == ()
    held = data_mapping(ds, opts, "r.csv", ds, "v.csv")
    assert held.validation is not None and held.validation.file == "v.csv"


def test_extra_inputs_are_stored_column_by_column() -> None:
    sig = ExtraSignals(
        values=np.zeros((3, 2)),
        columns=("P1", 4),
        names=("P1", "p2"),
        units=("bar", ""),
        ranges=((0.0, 10.0), (1.0, 2.0)),
        given=(True, False),
        outside=(0, 0),
    )
    assert extra_input_mapping(sig) == (
        ExtraInput(column="P1", name="P1", unit="bar", range=(0.0, 10.0), range_given=True),
        ExtraInput(column=4, name="p2", unit="", range=(1.0, 2.0), range_given=False),
    )


@pytest.fixture(scope="module")
def two_input() -> tuple[ValveModel, Dataset]:
    """A small two-input predictor, its data mapping naming the extra input P1_kPa
    (0..10 kPa), and a record that has the column."""
    g = np.random.default_rng(5)
    u, v = band_limited_uniform(400, rng=g), band_limited_uniform(400, rng=g)
    y = 0.7 * u + 0.3 * v
    net = NarxPredictor(na=1, nb=1, n_sigmoids=0, n_starts=1, analysis=False, rng=0)
    net.fit(u, y, extra=v[:, None])
    ds = Dataset(u=u, y=y, dt=0.1, extra={"P1_kPa": 10.0 * v}, source="r.csv")
    extra = (ExtraInput("P1_kPa", "P1_kPa", "kPa", (0.0, 10.0), True),)
    mapping = data_mapping(ds, ReadOptions(), "r.csv", extra=extra)
    return ValveModel(net, data_mapping=mapping), ds


def test_a_records_extra_inputs_are_read_as_the_mapping_says(two_input) -> None:
    valve, ds = two_input
    sig = extra_inputs_for(valve, ds)
    assert sig is not None and sig.names == ("P1_kPa",) and sig.ranges == ((0.0, 10.0),)
    np.testing.assert_allclose(sig.values[:, 0], ds.extra["P1_kPa"] / 10.0)
    notes: list[str] = []
    wide = extra_inputs_for(valve, ds, columns=["P1_kPa"], ranges=[(0.0, 20.0)], say=notes.append)
    assert wide is not None
    np.testing.assert_allclose(wide.values[:, 0], ds.extra["P1_kPa"] / 20.0)
    assert notes == [
        "note: overriding the extra inputs of MODEL: --extra-input-col P1_kPa (model: P1_kPa)"
    ]


def test_extra_inputs_that_do_not_fit_the_model_are_refused(two_input, small_model) -> None:
    valve, ds = two_input
    assert extra_inputs_for(ValveModel(small_model[0]), ds) is None
    with pytest.raises(ParameterError, match=r"v\.json is a single-input model"):
        extra_inputs_for(ValveModel(small_model[0]), ds, columns=["P1_kPa"], model_name="v.json")
    with pytest.raises(ParameterError, match="names 2 columns; MODEL takes 1 extra input"):
        extra_inputs_for(valve, ds, columns=["P1_kPa", "P2"])
    with pytest.raises(ParameterError, match="does not name their columns"):
        extra_inputs_for(valve.replace(data_mapping=None), ds)
    bare = Dataset(u=ds.u, y=ds.y, dt=0.1, source="r.csv")
    with pytest.raises(DataError, match=r"\(the extra input of MODEL\)"):
        extra_inputs_for(valve, bare)


def test_a_mapping_read_options_are_the_defaults_and_changes_override_them() -> None:
    stored = {"input_col": "CV", "input_range": (0.0, 100.0), "input_unit": "%", "dt": 1.0}
    opts = mapped_read_options(stored)
    assert (opts.input_col, opts.input_range, opts.input_unit, opts.dt) == ("CV", (0, 100), "%", 1)
    assert opts.start is None and opts.end is None
    moved = mapped_read_options(stored, {"input_col": "OP", "start": 60.0})
    assert (moved.input_col, moved.input_range, moved.start) == ("OP", (0.0, 100.0), 60.0)
    # a unit without its range: the unit's own range applies, not the stored one
    assert mapped_read_options(stored, {"input_unit": "mA"}).input_range is None
    both = mapped_read_options(stored, {"input_unit": "mA", "input_range": (4.0, 20.0)})
    assert both.input_range == (4.0, 20.0)
    assert mapped_read_options(stored, base={"time_col": "t"}).time_col == "t"
    assert (
        mapped_read_options({**stored, "time_col": "ts"}, base={"time_col": "t"}).time_col == "ts"
    )


def test_a_bad_stored_field_is_the_model_files_and_a_bad_change_the_callers() -> None:
    with pytest.raises(ModelFileError, match=r"^v\.json: field 'data\.read_options\.dt'"):
        mapped_read_options({"dt": -1.0}, model_name="v.json")
    with pytest.raises(ParameterError) as info:
        mapped_read_options({"dt": 1.0}, {"dt": -1.0})
    assert not isinstance(info.value, ModelFileError) and "dt" in info.value.params
