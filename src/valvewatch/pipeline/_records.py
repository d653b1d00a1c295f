"""One valve's record from its files: read each, join them in time order.

:func:`read_valve_record` is how ``fleet train``, ``fleet detect`` and the Python API
read a valve whose record spans several files (a historian's daily exports): each
file is read with the same options, the files must agree on sample time, units and
kind of time stamps and follow each other in time, and each is at least one segment
of its own (a gap between files is never filled).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .._errors import DataError
from ..data import Dataset, ReadOptions, read_dataset

__all__ = ["ValveRecord", "read_valve_record"]


class ValveRecord:
    """A valve's joined record and the absolute time of its samples.

    Attributes
    ----------
    data : Dataset
        The normalised record; each file is at least one segment of its own.
    time_s : ndarray of shape (n_samples,)
        Time of each sample, s: since 1970-01-01 UTC when the files have date-times
        (stamps without a zone are taken as UTC), else the files' own seconds.
    dated : bool
        Whether ``time_s`` counts from the epoch.
    """

    def __init__(self, data: Dataset, time_s: np.ndarray, dated: bool) -> None:
        self.data = data
        self.time_s = time_s
        self.dated = dated


def _epoch_s(stamp: str) -> float:
    ts = pd.Timestamp(stamp)
    if ts.tzinfo is None:
        ts = ts.tz_localize("UTC")
    return float(ts.value) / 1e9


def read_valve_record(
    files: Sequence[str], read: ReadOptions, *, valve: str = "valve"
) -> ValveRecord:
    """Read every file of a valve with ``read`` and join them (``start``/``end`` after).

    Parameters
    ----------
    files : sequence of str
        The valve's files, in time order.
    read : ReadOptions
        How to read each; its ``start`` / ``end`` (s after the joined record's first
        sample) are applied to the joined record.
    valve : str
        The valve's name, for messages.

    Raises
    ------
    DataError
        A file cannot be read, or the files disagree on the sample time, the units or
        the kind of time stamps, or are not in time order.
    """
    opts = read.replace(start=None, end=None)
    parts: list[Dataset] = []
    times: list[np.ndarray] = []
    dated: bool | None = None
    for f in files:
        ds = read_dataset(f, opts)
        ds.require_output()
        rep = ds.report
        is_dated = rep is not None and rep.time_start is not None
        assert ds.time_s is not None
        t = ds.time_s + (_epoch_s(rep.time_start) if is_dated and rep and rep.time_start else 0.0)
        if parts:
            first = parts[0]
            if dated != is_dated:
                raise DataError(
                    f"{f}: has {'date-time' if is_dated else 'seconds'} stamps, unlike {files[0]}"
                )
            if not np.isclose(ds.dt, first.dt, rtol=1e-9, atol=0):
                raise DataError(
                    f"{f}: sample time {ds.dt:g} s differs from {first.dt:g} s of "
                    f"{files[0]}; give dt to resample them alike"
                )
            if ds.input_map != first.input_map or ds.output_map != first.output_map:
                raise DataError(f"{f}: its units or ranges differ from those of {files[0]}")
            if t[0] <= times[-1][-1]:
                raise DataError(
                    f"{f}: starts before the end of the file before it; the files of a "
                    "valve must be in time order (a glob's matches are taken sorted by name)"
                )
        dated = is_dated
        parts.append(ds)
        times.append(t)
    first = parts[0]
    if len(parts) == 1:
        data, t_all = first, times[0]
    else:
        offsets = np.cumsum([0] + [p.n_samples for p in parts])
        segs = tuple(
            (int(a + o), int(b + o))
            for p, o in zip(parts, offsets, strict=False)
            for a, b in p.segments
        )
        t_all = np.concatenate(times)
        data = Dataset(
            u=np.concatenate([p.u for p in parts]),
            y=np.concatenate([p.require_output() for p in parts]),
            dt=first.dt,
            input_name=first.input_name,
            output_name=first.output_name,
            input_map=first.input_map,
            output_map=first.output_map,
            time_s=t_all - t_all[0],
            segments=segs,
            source=files[0],
        )
    if read.start is not None or read.end is not None:
        rel = t_all - t_all[0]
        keep = np.ones(rel.size, dtype=bool)
        if read.start is not None:
            keep &= rel >= read.start
        if read.end is not None:
            keep &= rel < read.end
        idx = np.flatnonzero(keep)
        if idx.size == 0:
            raise DataError(f"{files[0]}: no sample between start and end of valve {valve}")
        a, b = int(idx[0]), int(idx[-1]) + 1
        segs = data.segments_in(a, b, 1)
        data = data.take(a, b, segs)
        t_all = t_all[a:b]
    return ValveRecord(data, t_all, bool(dated))
