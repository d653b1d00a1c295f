"""Reading a wide table (a column per signal) into a :class:`Dataset`."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._build import Found, build, find_time, mapping, max_gap_s, median_step, on_grid, range_check
from ._build import signal as read_signal
from ._columns import find_column, missing_column_message
from ._dataset import Dataset
from ._options import ReadOptions
from ._table import RawTable
from ._time import Grid, dedupe, parse_time, resample_one


def _columns(
    table: RawTable, in_pos: int | None, opts: ReadOptions, require_output: bool
) -> tuple[int, int | None, int | None]:
    """Positions of the input, output and time columns (output and time may be absent)."""
    name = table.source
    if in_pos is None:
        raise DataError(
            missing_column_message(table, opts.input_col, "input_col"), params=("input_col",)
        )
    out_pos = None
    if opts.output_col is not None:
        out_pos = find_column(table, opts.output_col, "output_col")
        if out_pos is None and require_output:
            raise DataError(
                missing_column_message(table, opts.output_col, "output_col"),
                params=("output_col",),
            )
    if out_pos is not None and out_pos == in_pos:
        raise DataError(
            f"{name}: input_col and output_col both name column {table.label(in_pos)}",
            params=("input_col", "output_col"),
        )
    time_pos = find_time(table, opts.time_col)
    if time_pos is not None and time_pos in (in_pos, out_pos):
        raise DataError(f"{name}: the time column {table.label(time_pos)} is also a signal column")
    return in_pos, out_pos, time_pos


def _time_axis(
    table: RawTable,
    time_pos: int | None,
    vals: list[NDArray[np.float64]],
    row_ids: NDArray[np.int64],
    opts: ReadOptions,
    found: Found,
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]], NDArray[np.int64]]:
    """Time of each row (rows without one dropped, repeats merged); fills ``found``'s time."""
    name = table.source
    if time_pos is None:
        if opts.dt is None:
            raise DataError(
                f"{name}: no time column '{opts.time_col}'; name it with time_col or give the "
                "sample time with dt",
                params=("time_col", "dt"),
            )
        found.dt, found.dt_source = float(opts.dt), "given"
        return np.arange(table.n_rows, dtype=np.float64) * found.dt, vals, row_ids
    pt = parse_time(table, time_pos, time_format=opts.time_format)
    found.time_kind, found.time_start = pt.kind, pt.start
    t = pt.seconds
    has_t = ~np.isnan(t)
    found.rows_without_time = int(t.size - np.count_nonzero(has_t))
    if found.rows_without_time:
        if found.rows_without_time == t.size:
            raise DataError(f"{name}: time column {table.label(time_pos)} has no values")
        sel = np.flatnonzero(has_t)
        t, vals, row_ids = t[sel], [v[sel] for v in vals], row_ids[sel]
    t, vals, row_ids, found.n_dup = dedupe(
        t, vals, row_ids, policy=opts.duplicates, table=table, time_label=table.label(time_pos)
    )
    dt = opts.dt
    found.dt = float(dt) if dt is not None else median_step(t, name)
    found.dt_source = "given" if dt is not None else "median time step"
    return t, vals, row_ids


def read_wide(
    table: RawTable, in_pos: int | None, opts: ReadOptions, require_output: bool
) -> Dataset:
    """The record of a table with one column per signal."""
    in_pos, out_pos, time_pos = _columns(table, in_pos, opts, require_output)
    in_map = mapping(opts.input_range, opts.input_unit, table.names[in_pos], "kPa")
    out_name = table.names[out_pos] if out_pos is not None else ""
    out_map = mapping(opts.output_range, opts.output_unit, out_name, "fraction")
    found = Found("wide", 0.0, "", 0, {}, {}, 0, None, "index", {}, in_map, out_map,
                  list(table.notes))  # fmt: skip
    cols = [in_pos] + ([out_pos] if out_pos is not None else [])
    vals = []
    row_ids = table.row_ids()
    for role, c in zip(("input", "output"), cols, strict=False):
        v, n_miss = read_signal(table, c, None, opts.missing_values, found.status, role)
        found.missing[table.names[c]] = n_miss
        vals.append(v)
    for v, c, m, opt in zip(
        vals, cols, (in_map, out_map), ("input_range", "output_range"), strict=False
    ):
        range_check(v, m, table, c, row_ids, opt)
    t, vals, row_ids = _time_axis(table, time_pos, vals, row_ids, opts, found)
    complete = all(not np.isnan(v).any() for v in vals)
    # a complete record's series are its arrays (masking copies a long one's twice)
    series = [(t, v) if complete else (t[~np.isnan(v)], v[~np.isnan(v)]) for v in vals]
    grid = on_grid(t, series, complete, found.dt, opts, table.source)
    done = {c: v for c, v in zip(cols, grid.values, strict=True)}
    if time_pos is not None:
        done[time_pos] = grid.time
    extra = _extra(table, grid, t, row_ids, found.dt, max_gap_s(opts, found.dt), opts, done)
    found.columns = {"input": table.names[in_pos]}
    if out_pos is not None:
        found.columns["output"] = table.names[out_pos]
    if time_pos is not None:
        found.columns["time"] = table.names[time_pos]
    names = (table.names[in_pos], table.names[out_pos] if out_pos is not None else None)
    return build(table, grid, found, opts, names, extra)


def _extra(
    table: RawTable,
    grid: Grid,
    t: NDArray[np.float64],
    row_ids: NDArray[np.int64],
    dt: float,
    gap: float,
    opts: ReadOptions,
    done: dict[int, NDArray[np.float64]],
) -> dict[str, NDArray[np.float64]]:
    """The file's columns aligned with the samples (numeric ones only when resampled).

    ``done`` holds the columns already on the grid (the signals, the time).
    """
    out: dict[str, NDArray[np.float64]] = {}
    numeric = table.numeric_columns()
    if numeric is not None and not grid.resampled:
        same = row_ids.size == table.n_rows
        for c, n in enumerate(table.names):
            if n not in out:
                out[n] = numeric[c] if same else numeric[c][row_ids]
        return out
    import pandas as pd

    frame = table.frame
    same_rows = row_ids.size == len(frame)
    for c, n in enumerate(table.names):
        if n in out:
            continue
        s = frame[c]
        if not grid.resampled:
            out[n] = s.to_numpy() if same_rows else s.loc[pd.Index(row_ids)].to_numpy()
            continue
        if c in done:
            out[n] = done[c]
            continue
        if not pd.api.types.is_numeric_dtype(s.dtype) or pd.api.types.is_bool_dtype(s.dtype):
            continue
        assert grid.grid is not None and grid.keep is not None
        v = s.loc[pd.Index(row_ids)].to_numpy(dtype=np.float64, na_value=np.nan)
        ok = ~np.isnan(v)
        g, _ = resample_one(t[ok], v[ok], grid.grid, dt=dt, max_gap=gap, policy=opts.resample)
        out[n] = g[grid.keep]
    return out
