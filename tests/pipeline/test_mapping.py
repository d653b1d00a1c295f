"""The data mapping a trained model stores (:func:`valvewatch.pipeline.data_mapping`)."""

from __future__ import annotations

import numpy as np

from valvewatch.data import ExtraSignals, ReadOptions, read_dataset
from valvewatch.model import ExtraInput
from valvewatch.pipeline import data_mapping, extra_input_mapping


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
