"""The data mapping a trained model stores: how its record was read, and its span.

:func:`data_mapping` is what ``valvewatch train`` stores in the model file, so that
``detect`` and ``predict`` read a new record as the training record was read (its
columns, ranges in effect, sample time, extra inputs); a model trained from Python
stores the same with ``valve.replace(data_mapping=data_mapping(...))``.
"""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any

from ..data import Dataset, ExtraSignals, ReadOptions
from ..model import MAPPED_OPTIONS, DataMapping, ExtraInput, TrainingRecord

__all__ = ["data_mapping", "extra_input_mapping"]


def extra_input_mapping(sig: ExtraSignals) -> tuple[ExtraInput, ...]:
    """The extra measured inputs ``sig`` (a training's) as a data mapping stores them."""
    return tuple(
        ExtraInput(column=c, name=n, unit=u, range=r, range_given=g)
        for c, n, u, r, g in zip(
            sig.columns, sig.names, sig.units, sig.ranges, sig.given, strict=True
        )
    )


def data_mapping(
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
    normalised and sampled as the training record was.

    Parameters
    ----------
    ds : Dataset
        The training record, as read with ``opts``.
    opts : ReadOptions
        How it was read.
    file : str
        Its file(s), as the model file names them.
    validation, validation_file : Dataset, str or None
        The validation record and its file(s), when there is one.
    extra : tuple of ExtraInput
        The extra measured inputs of a multi-input model (:func:`extra_input_mapping`).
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
