"""Several recordings of a valve as one :class:`~valvewatch.data.Dataset`, end to end."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._errors import ParameterError
from ._dataset import Dataset

__all__ = ["join_records"]


def join_records(records: Sequence[Dataset]) -> Dataset:
    """One dataset of several recordings of a valve: each record's segments, end to end.

    Every segment of every record stays a segment of its own (the joined record has
    a segment bound at each record's boundary), so nothing is fitted across records.
    The records are joined in the order given, whatever their time stamps (for a
    historian's files that follow each other in time,
    :func:`valvewatch.pipeline.read_valve_record` also checks their order). The
    names, maps and source are the first record's; an extra column is kept when every
    record has it.

    Parameters
    ----------
    records : sequence of Dataset
        The records, each with its output (the stem position).

    Raises
    ------
    ParameterError
        The records differ in sample time.
    DataError
        A record has no output.
    """
    if len(records) == 1:
        return records[0]
    first = records[0]
    for r in records[1:]:
        if not np.isclose(r.dt, first.dt, rtol=1e-9):
            raise ParameterError(
                f"{r.source}: sample time {r.dt:g} s differs from {first.dt:g} s of "
                f"{first.source}; resample the records to one --dt"
            )
    segs: list[tuple[int, int]] = []
    offset = 0
    for r in records:
        segs += [(a + offset, b + offset) for a, b in r.segments]
        offset += r.n_samples
    ys = [r.require_output() for r in records]
    return Dataset(
        u=np.concatenate([r.u for r in records]),
        y=np.concatenate(ys),
        dt=first.dt,
        input_name=first.input_name,
        output_name=first.output_name,
        input_map=first.input_map,
        output_map=first.output_map,
        time_s=np.concatenate([np.asarray(r.time_s) for r in records]),
        segments=tuple(segs),
        source=", ".join(str(r.source) for r in records),
        extra={
            k: np.concatenate([np.asarray(r.extra[k]) for r in records])
            for k in first.extra
            if all(k in r.extra for r in records)
        },
    )
