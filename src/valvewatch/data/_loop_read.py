"""Reading a :class:`~valvewatch.data.LoopRecord` from a data file (:func:`read_loop`).

The file is read by the data layer's readers (CSV, the ``PROCESSDATA`` export,
Parquet, MATLAB; wide or long layout) with its rules for time stamps, repeated stamps,
missing values and gaps; the mode is held from one stamp to the next (never
interpolated), and a manual stretch splits the record as a gap does. The module also
registers, for the ``PROCESSDATA`` export, the columns a valve record read with the
default options takes (:func:`loop_defaults`), so that ``inspect`` opens it as it is.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError, ParameterError
from ._build import (
    RANGE_TOLERANCE,
    Found,
    _report,
    find_time,
    mapping,
    median_step,
    on_grid,
    range_check,
)
from ._build import signal as read_signal
from ._columns import find_column, matching_columns, unit_of
from ._dataset import Mapping
from ._io import FORMAT_DEFAULTS, read_raw_table
from ._long import long_columns
from ._loop import (
    AUTO_MODES,
    LOOP_ROLES,
    LOOP_TYPES,
    Column,
    LoopRecord,
    find_role,
    loop_type_of_tag,
    mode_flags,
    required_role,
    runs_of,
)
from ._options import ReadOptions, read_options
from ._table import RawTable
from ._time import Grid, dedupe, parse_time, resample_one

__all__ = ["loop_defaults", "read_loop"]


#: No range to check: the PV and the setpoint are in their own engineering units.
_ANY = Mapping(-1e300, 1e300)


@dataclass
class _Read:
    """What the wide or the long path found: time, numeric signals, mode flags, names."""

    t: NDArray[np.float64]
    values: dict[str, NDArray[np.float64]]
    series_t: dict[str, NDArray[np.float64]]
    mode: tuple[NDArray[np.float64], NDArray[np.float64]] | None
    names: dict[str, str]
    found: Found
    complete: bool


def _check_distinct(names: dict[str, str], table: RawTable) -> None:
    seen: dict[str, str] = {}
    for role, n in names.items():
        if n in seen:
            raise DataError(
                f"{table.source}: {seen[n]}_col and {role}_col both name column '{n}'",
                params=(f"{seen[n]}_col", f"{role}_col"),
            )
        seen[n] = role


def _maps(names: dict[str, str], op_range: tuple[float, float] | None) -> dict[str, Mapping]:
    """How the OP (and a position) map to 0..1 of the valve's span."""
    maps = {"op": mapping(op_range, None, names["op"], "%")}
    if "position" in names:
        maps["position"] = mapping(None, None, names["position"], "fraction")
    return maps


def _wide(
    table: RawTable,
    given: dict[str, Column | None],
    op_range: tuple[float, float] | None,
    opts: ReadOptions,
    auto_modes: Sequence[str],
) -> tuple[_Read, dict[str, Mapping]]:
    from ._wide import _time_axis

    pos = {r: find_role(table.names, given[r], r, f"{r}_col", table) for r in LOOP_ROLES}
    for r in ("op", "pv"):
        pos[r] = required_role(pos[r], table, r, table.names)
    cols = {r: p for r, p in pos.items() if p is not None}
    names = {r: table.names[p] for r, p in cols.items()}
    _check_distinct(names, table)
    maps = _maps(names, op_range)
    found = _found("wide", table, maps)
    time_pos = find_time(table, opts.time_col)
    if time_pos is not None and time_pos in cols.values():
        raise DataError(f"{table.source}: the time column {table.label(time_pos)} is also a signal")
    row_ids = table.row_ids()
    vals: list[NDArray[np.float64]] = []
    for r, c in cols.items():
        if r == "mode":
            vals.append(mode_flags(table, c, None, auto_modes))
            continue
        v, n_miss = read_signal(table, c, None, opts.missing_values, found.status, r.upper())
        found.missing[names[r]] = n_miss
        strict = maps.get(r, _ANY) if r != "op" or op_range is not None else _ANY
        range_check(v, strict, table, c, row_ids, f"{r}_range")
        vals.append(v)
    t, vals, _ = _time_axis(table, time_pos, vals, row_ids, opts, found)
    if time_pos is not None:
        found.columns["time"] = table.names[time_pos]
    got = dict(zip(cols, vals, strict=True))
    mode = got.pop("mode", None)
    complete = all(not np.isnan(v).any() for v in got.values())
    read = _Read(t, got, {r: t for r in got}, None if mode is None else (t, mode), names,
                 found, complete)  # fmt: skip
    return read, maps


def _found(layout: str, table: RawTable, maps: dict[str, Mapping]) -> Found:
    return Found(layout, 0.0, "", 0, {}, {}, 0, None, "index", {}, maps["op"], _ANY,
                 list(table.notes))  # fmt: skip


def _long(
    table: RawTable,
    lcols: tuple[int, int, int | None],
    given: dict[str, Column | None],
    op_range: tuple[float, float] | None,
    opts: ReadOptions,
    auto_modes: Sequence[str],
) -> tuple[_Read, dict[str, Mapping]]:
    import pandas as pd

    from ._long import _series

    tag_pos, value_pos, _ = lcols
    time_pos = find_time(table, opts.time_col)
    if time_pos is None:
        raise DataError(
            f"{table.source}: a long (tag, time, value) table needs a time column; name it "
            "with time_col",
            params=("time_col",),
        )
    tags = table.frame[tag_pos].astype("string").str.strip()
    unique = [str(u) for u in pd.unique(tags.dropna())]
    pos = {r: find_role(unique, given[r], r, f"{r}_col", table) for r in LOOP_ROLES}
    for r in ("op", "pv"):
        pos[r] = required_role(pos[r], table, r, unique)
    names = {r: unique[p] for r, p in pos.items() if p is not None}
    _check_distinct(names, table)
    maps = _maps(names, op_range)
    found = _found("long", table, maps)
    pt = parse_time(table, time_pos, time_format=opts.time_format)
    found.time_kind, found.time_start = pt.kind, pt.start
    values, series_t, mode = {}, {}, None
    for r, tag in names.items():
        mask = (tags == tag).fillna(False).to_numpy(dtype=bool)
        if r == "mode":
            mode = _long_mode(table, mask, (pt, time_pos, value_pos), opts, auto_modes)
            continue
        strict = maps.get(r, _ANY) if r != "op" or op_range is not None else _ANY
        t, v = _series(table, lcols, tag, mask, strict, f"{r}_range", r.upper(),
                       (pt, time_pos), opts, found)  # fmt: skip
        values[r], series_t[r] = v, t
    found.columns.update({"tag": table.names[tag_pos], "value": table.names[value_pos],
                          "time": table.names[time_pos]})  # fmt: skip
    t_op = series_t["op"]
    same = all(s.shape == t_op.shape and np.array_equal(s, t_op) for s in series_t.values())
    complete = same and sum(found.missing.values()) == 0
    found.dt = float(opts.dt) if opts.dt is not None else median_step(t_op, table.source)
    found.dt_source = "given" if opts.dt is not None else "median time step"
    return _Read(t_op, values, series_t, mode, names, found, complete), maps


def _long_mode(
    table: RawTable,
    mask: NDArray[np.bool_],
    where: tuple[object, int, int],
    opts: ReadOptions,
    auto_modes: Sequence[str],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    pt, time_pos, value_pos = where
    flags = mode_flags(table, value_pos, mask, auto_modes)
    t = pt.seconds[mask]  # type: ignore[attr-defined]
    has_t = ~np.isnan(t)
    rows = table.frame.index.to_numpy(dtype=np.int64)[mask][has_t]
    t, (flags,), _, _ = dedupe(
        t[has_t], [flags[has_t]], rows, policy=opts.duplicates, table=table,
        time_label=f"{table.label(time_pos)} (mode)",
    )  # fmt: skip
    return t, flags


def _on_grid(read: _Read, opts: ReadOptions, source: str) -> tuple[Grid, NDArray[np.bool_]]:
    """The numeric signals on one grid, and the automatic flag of each of its samples."""
    from ._build import max_gap_s

    dt = read.found.dt
    roles = list(read.values)
    series = []
    for r in roles:
        v, t = read.values[r], read.series_t[r]
        ok = ~np.isnan(v)
        series.append((t[ok], v[ok]))
    grid = on_grid(read.t, series, read.complete, dt, opts, source)
    if read.mode is None:
        return grid, np.ones(grid.time.size, dtype=bool)
    tm, flags = read.mode
    if not grid.resampled:
        return grid, flags > 0.5
    ok = ~np.isnan(flags)
    assert grid.grid is not None and grid.keep is not None
    g, _ = resample_one(tm[ok], flags[ok], grid.grid, dt=dt, max_gap=max_gap_s(opts, dt),
                        policy="previous")  # fmt: skip
    return grid, np.nan_to_num(g[grid.keep], nan=0.0) > 0.5


def _tag_of(names: dict[str, str]) -> str | None:
    """The tag the OP and PV names share (``FIC101.MV`` and ``FIC101.PV``: ``FIC101``)."""
    op, pv = names["op"], names["pv"]
    a, b = op.rsplit(".", 1)[0], pv.rsplit(".", 1)[0]
    if "." in op and a == b:
        return a
    return None


def read_loop(
    path: str | os.PathLike[str],
    *,
    op_col: Column | None = None,
    pv_col: Column | None = None,
    sp_col: Column | None = None,
    mode_col: Column | None = None,
    position_col: Column | None = None,
    op_range: tuple[float, float] | None = None,
    loop_type: str | None = None,
    tag: str | None = None,
    auto_modes: Sequence[str] = AUTO_MODES,
    options: ReadOptions | None = None,
) -> LoopRecord:
    """Read one control loop's record from a data file.

    Parameters
    ----------
    path : path-like
        A file that :func:`~valvewatch.data.read_raw_table` reads (CSV/TSV/TXT, the
        ``PROCESSDATA`` export, Parquet, MATLAB), in wide or long layout.
    op_col, pv_col, sp_col, mode_col, position_col : str or int, optional
        The columns (tags, in a long table) of the controller output, the process
        variable, the setpoint, the mode and a measured valve position; found by name
        when not given (see the module's notes). OP and PV are required.
    op_range : (float, float), optional
        The OP values that are 0 and 100 % of the valve's span; by default the unit in
        the column's name, else %.
    loop_type : str, optional
        One of :data:`LOOP_TYPES`; by default read from the tag's letters.
    tag : str, optional
        The loop's tag; by default the name the OP and PV columns share.
    auto_modes : sequence of str
        The mode values that mean automatic (ignoring case); any other is manual.
    options : ReadOptions, optional
        The format and time options (time column, dt, layout, tag/value/quality
        columns, delimiter, gaps, duplicates, missing texts, start/end); its input and
        output columns and ranges are not used.

    Raises
    ------
    DataError
        With the file and the line, column or option that is wrong.
    ParameterError
        An option outside what it accepts.
    """
    opts = read_options(options)
    if loop_type is not None and loop_type not in LOOP_TYPES:
        raise ParameterError(
            f"The 'loop_type' parameter of read_loop must be one of {', '.join(LOOP_TYPES)}. "
            f"Got {loop_type!r} instead.",
            params=("loop_type",),
        )
    table = read_raw_table(path, delimiter=opts.delimiter, decimal=opts.decimal,
                           mat_var=opts.mat_var, mat_channels=opts.mat_channels)  # fmt: skip
    if table.n_rows == 0:
        what = "a header but no data rows" if table.file_format != "mat" else "no samples"
        raise DataError(f"{table.source}: the file has {what}")
    given = dict(zip(LOOP_ROLES, (op_col, pv_col, sp_col, mode_col, position_col), strict=True))
    lcols = None
    if opts.layout == "long" or (
        opts.layout == "auto" and table.has_header
        and find_role(table.names, None, "op", "op_col", table) is None
        and (op_col is None or not matching_columns(table.names, str(op_col)))
    ):  # fmt: skip
        lcols = long_columns(table, opts, explicit=opts.layout == "long")
    if lcols is None:
        read, maps = _wide(table, given, op_range, opts, auto_modes)
    else:
        read, maps = _long(table, lcols, given, op_range, opts, auto_modes)
    return _record(table, read, maps, opts, loop_type, tag)


def _record(
    table: RawTable,
    read: _Read,
    maps: dict[str, Mapping],
    opts: ReadOptions,
    loop_type: str | None,
    tag: str | None,
) -> LoopRecord:
    grid, auto = _on_grid(read, opts, table.source)
    found = read.found
    op, in_span = _op_in_span(grid.values[list(read.values).index("op")], maps["op"])
    if not in_span:
        found.notes.append(
            f"the OP ('{read.names['op']}') is not a % of the valve's span "
            f"({np.min(op):.6g}..{np.max(op):.6g}); it is kept in its own units (a cascade "
            "master's output?): give op_range to map it to the span"
        )
    found.columns.update(read.names)
    report = _report(table, grid, found, opts)
    vals = dict(zip(read.values, grid.values, strict=True))
    in_data = np.zeros(grid.time.size, dtype=bool)
    for a, b in grid.segments:
        in_data[a:b] = True
    bounds = np.zeros(grid.time.size, dtype=bool)
    bounds[[a for a, _ in grid.segments]] = True  # a gap: a new segment starts here
    segs = tuple(piece for a, b in runs_of(auto & in_data) for piece in _split_at(a, b, bounds))
    tag = tag if tag is not None else _tag_of(read.names)
    source = "given" if loop_type is not None else ""
    if loop_type is None:
        loop_type = loop_type_of_tag(tag or read.names["op"])
        source = "tag" if loop_type is not None else ""
    rec = LoopRecord(
        op=op,
        op_in_span=in_span,
        pv=vals["pv"],
        dt=found.dt,
        sp=vals.get("sp"),
        auto=auto,
        position=None
        if "position" not in vals
        else 100.0 * maps["position"].normalise(vals["position"]),
        time_s=grid.time,
        segments=segs,
        tag=tag,
        loop_type=loop_type,
        loop_type_source=source,
        pv_unit=unit_of(read.names["pv"]),
        source=table.source,
        time_start=found.time_start,
        columns=dict(read.names),
        report=report,
    )
    if opts.start is None and opts.end is None:
        return rec
    return _between(rec, opts.start, opts.end)


def _op_in_span(values: NDArray[np.float64], m: Mapping) -> tuple[NDArray[np.float64], bool]:
    """The OP in % of the span, or as recorded (False) when it lies beyond the span."""
    lo, hi = min(m.low, m.high), max(m.low, m.high)
    tol = RANGE_TOLERANCE * (hi - lo)
    if np.any((values < lo - tol) | (values > hi + tol)):
        return values, False
    return 100.0 * m.normalise(values), True


def _split_at(a: int, b: int, starts: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """``[a, b)`` split where a data segment starts inside it."""
    cuts = [a] + [int(k) for k in np.flatnonzero(starts[a + 1 : b]) + a + 1] + [b]
    return [(x, y) for x, y in itertools.pairwise(cuts) if y > x]


def _between(rec: LoopRecord, start_s: float | None, end_s: float | None) -> LoopRecord:
    """The samples from ``start_s`` to before ``end_s`` (s after the first sample)."""
    assert rec.time_s is not None and rec.auto is not None
    rel = rec.time_s - rec.time_s[0]
    tol = 1e-9 * max(rec.dt, 1.0)
    lo = 0 if start_s is None else int(np.searchsorted(rel, start_s - tol, side="left"))
    hi = rec.n_samples if end_s is None else int(np.searchsorted(rel, end_s - tol, "left"))
    if hi <= lo:
        raise DataError(
            f"{rec.source}: no samples between {start_s or 0:g} s and "
            f"{'the end' if end_s is None else f'{end_s:g} s'} (the record spans {rel[-1]:g} s)",
            params=("start", "end"),
        )
    segs = tuple((max(a, lo) - lo, min(b, hi) - lo) for a, b in rec.segments
                 if min(b, hi) > max(a, lo))  # fmt: skip

    return rec.between_samples(lo, hi, segs)


def loop_defaults(table: RawTable, opts: ReadOptions) -> ReadOptions:
    """The columns a ``PROCESSDATA`` loop export gives a valve record read with the defaults.

    When the options name the default input and output columns and the export has
    neither, its controller output (% of span) is the input and its process variable,
    over the record's own range, the output, so that ``inspect`` and the other readers of
    :func:`~valvewatch.data.read_dataset` open the file without options. A note in the
    read report says that the output is a process variable, not a stem position.
    """
    from ._missing import numeric_column
    from ._options import DEFAULT_INPUT, DEFAULT_OUTPUT

    if opts.input_col != DEFAULT_INPUT or opts.output_col != DEFAULT_OUTPUT:
        return opts
    if find_column(table, DEFAULT_INPUT, "input_col") is not None:
        return opts
    op = find_role(table.names, None, "op", "op_col", table)
    pv = find_role(table.names, None, "pv", "pv_col", table)
    if op is None or pv is None:
        return opts
    changes: dict[str, object] = {"input_col": table.names[op], "output_col": table.names[pv]}
    if opts.input_range is None and opts.input_unit is None:
        changes["input_unit"] = "%"
    if opts.output_range is None:
        with np.errstate(invalid="ignore"):
            v = numeric_column(table, pv, missing_values=opts.missing_values)
        if np.isnan(v).all():
            return opts
        lo, hi = float(np.nanmin(v)), float(np.nanmax(v))
        changes["output_range"] = (lo, hi) if hi > lo else (lo - 1.0, lo + 1.0)
    table.notes.append(
        "a control loop's export: the input is its controller output and the output its "
        "process variable over the record's own range, not a stem position (loop-check "
        "reads it as a loop)"
    )
    return opts.replace(**changes)


FORMAT_DEFAULTS["processdata"] = loop_defaults
