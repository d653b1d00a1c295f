"""The data mapping stored in a trained model: how its record was read, and its span."""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any

from ..data import (
    Dataset,
    ReadOptions,
)
from ..model import MAPPED_OPTIONS, DataMapping, ExtraInput, TrainingRecord


def mapping_of(
    ds: Dataset,
    opts: ReadOptions,
    file: str,
    validation: Dataset | None = None,
    validation_file: str | None = None,
    extra: tuple[ExtraInput, ...] = (),
) -> DataMapping:
    """The data mapping to store in a model trained on ``ds`` read with ``opts``.

    The ranges and the sample time are those in effect for ``ds`` (given, or found
    from the units and the time stamps), so that a record read with the mapping is
    normalised and sampled as the training record was. ``extra`` holds the extra
    measured inputs of a multi-input model.
    """
    stored: dict[str, Any] = {k: getattr(opts, k) for k in MAPPED_OPTIONS}
    stored["input_range"] = (float(ds.input_map.low), float(ds.input_map.high))
    stored["output_range"] = (float(ds.output_map.low), float(ds.output_map.high))
    stored["dt"] = float(ds.dt)
    return DataMapping(
        read_options=stored,
        input_name=str(ds.input_name),
        output_name=str(ds.output_name),
        input_unit=str(ds.input_map.unit),
        output_unit=str(ds.output_map.unit),
        train=_record(ds, file),
        validation=None if validation is None else _record(validation, validation_file),
        extra_inputs=tuple(extra),
    )


def _record(ds: Dataset, file: str | None) -> TrainingRecord:
    t = ds.time_s
    start = 0.0 if t is None else float(t[0])
    end = start + ds.n_samples * ds.dt if t is None else float(t[-1]) + float(ds.dt)
    t0 = getattr(ds.report, "time_start", None) if ds.report is not None else None
    start_time = end_time = None
    if isinstance(t0, str):
        try:
            origin = datetime.fromisoformat(t0)
            start_time = (origin + timedelta(seconds=start)).isoformat()
            end_time = (origin + timedelta(seconds=end)).isoformat()
        except ValueError:
            pass
    return TrainingRecord(
        file=None if file is None else str(file),
        samples=int(ds.n_samples),
        start_s=start,
        end_s=end,
        start_time=start_time,
        end_time=end_time,
    )
