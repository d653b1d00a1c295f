"""Pieces shared by the wide and the long readers: units, range checks, the report, the record."""

from __future__ import annotations

import itertools
import logging
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import _limits
from .._errors import DataError
from ._columns import UNIT_RANGES, find_column, missing_column_message, normalise_unit, unit_of
from ._dataset import Dataset, Mapping
from ._missing import numeric_column
from ._options import DEFAULT_MAX_GAP_SAMPLES, DEFAULT_OUTPUT, DEFAULT_TIME, ReadOptions
from ._report import ReadReport
from ._table import RawTable
from ._text import delimiter_name
from ._time import Grid, is_regular, regularise

logger = logging.getLogger("valvewatch.data._io")

_TIME_NAMES = ("time", "timestamp", "datetime", "date_time", "date", "t", "t_s", "zeit", "ts")


#: Measured values are accepted up to this fraction of the span beyond either end of their
#: range (transmitters read -0.5 % at the seat and 100.7 % at the top, and noise at a
#: travel stop does the same); values further out are an error. They are kept as measured.
RANGE_TOLERANCE = 0.05


def range_check(
    values: NDArray[np.float64],
    m: Mapping,
    table: RawTable,
    col: int,
    rows: NDArray[np.int64],
    option: str,
) -> None:
    """A :class:`DataError` for the first value outside the range ``m`` maps to 0..1.

    Values up to :data:`RANGE_TOLERANCE` of the span beyond either end are measurements
    (noise at a travel stop, a transmitter that reads -0.5 %) and pass.
    """
    lo, hi = min(m.low, m.high), max(m.low, m.high)
    tol = RANGE_TOLERANCE * (hi - lo)
    with np.errstate(invalid="ignore"):
        out = np.flatnonzero((values < lo - tol) | (values > hi + tol))
    if out.size:
        k = int(out[0])
        raise DataError(
            f"{table.source}: column {table.label(col)} has {out.size} values outside "
            f"{m.describe()} beyond its {100 * RANGE_TOLERANCE:g} % tolerance, "
            f"{lo - tol:g}..{hi + tol:g} (first at {table.where(rows[k])}: {values[k]:g}); "
            f"use {option}=(LO, HI) to declare its range",
            params=(option,),
        )


def mapping(
    given: tuple[float, float] | None, unit_opt: str | None, name: str, default_unit: str
) -> Mapping:
    """The map to 0..1 of a signal: the given range, else its unit's, else the default unit's."""
    unit = normalise_unit(unit_opt) if unit_opt else unit_of(name)
    if given is not None:
        lo, hi = float(given[0]), float(given[1])
    elif unit in UNIT_RANGES:
        lo, hi = UNIT_RANGES[unit]
    else:
        lo, hi = UNIT_RANGES[default_unit]
        unit = unit or default_unit
    try:
        return Mapping(lo, hi, unit)
    except DataError as exc:
        raise DataError(f"range of '{name}': {exc}") from None


def find_time(table: RawTable, time_col: str | int | None) -> int | None:
    """Position of the time column: the named one, else one with a usual time name."""
    if time_col is None:
        return None
    pos = find_column(table, time_col, "time_col")
    if pos is not None:
        return pos
    if time_col != DEFAULT_TIME:
        raise DataError(missing_column_message(table, time_col, "time_col"), params=("time_col",))
    if not table.has_header:
        return None
    for cand in _TIME_NAMES:
        hits = [i for i, n in enumerate(table.names) if n.strip().lower() == cand]
        if len(hits) == 1:
            return hits[0]
    return None


def median_step(t: NDArray[np.float64], source: str) -> float:
    """The sample time from the stamps: the median positive step, to 12 digits."""
    step = np.diff(t)
    step = step[step > 0]
    if step.size == 0:
        raise DataError(f"{source}: one sample time gives no sample time; give dt", params=("dt",))
    # 12 significant digits: float stamps such as k * 0.1 differ from dt by rounding only
    return float(f"{float(np.median(step)):.12g}")


def signal(
    table: RawTable,
    col: int,
    rows: NDArray[np.bool_] | None,
    missing_values: Iterable[str],
    status: dict[str, int],
    what: str,
) -> tuple[NDArray[np.float64], int]:
    """The numbers of a column (missing cells NaN, their status texts counted in ``status``)."""
    counts: dict[str, int] = {}
    v = numeric_column(table, col, rows=rows, missing_values=missing_values, counts=counts)
    n_missing = int(np.count_nonzero(np.isnan(v)))
    if n_missing == v.size:
        detail = ", ".join(f"{n} {k!r}" for k, n in sorted(counts.items(), key=lambda kv: -kv[1]))
        raise DataError(
            f"{table.source}: {what} column {table.label(col)} has no values (all {v.size} "
            f"cells are missing: {detail or 'empty'})"
        )
    for k, n in counts.items():
        status[k] = status.get(k, 0) + n
    return v, n_missing


def max_gap_s(opts: ReadOptions, dt: float) -> float:
    """Longest bridged step, s: the option, else three sample times."""
    return float(opts.max_gap) if opts.max_gap is not None else DEFAULT_MAX_GAP_SAMPLES * dt


def on_grid(
    t: NDArray[np.float64],
    series: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    complete: bool,
    dt: float,
    opts: ReadOptions,
    source: str,
) -> Grid:
    """The signals on a fixed grid: as they are when complete and regular, else resampled."""
    if complete and is_regular(t, dt):
        if t.size > _limits.MAX_SAMPLES:
            raise DataError(
                f"{source}: {t.size:,} samples are more than the {_limits.MAX_SAMPLES:,} a "
                "record may hold in memory; read a part of it with start/end",
                params=("start", "end"),
            )
        return Grid(t, [v for _, v in series], ((0, t.size),), False, 0, None, None)
    return regularise(
        series, dt=dt, max_gap=max_gap_s(opts, dt), policy=opts.resample, source=source
    )


@dataclass
class Found:
    """What a reader found, for :func:`build`: counts, time kind, columns and maps."""

    layout: str
    dt: float
    dt_source: str
    n_dup: int
    missing: dict[str, int]
    status: dict[str, int]
    rows_without_time: int
    time_start: str | None
    time_kind: str
    columns: dict[str, str]
    in_map: Mapping
    out_map: Mapping
    notes: list[str]


def build(
    table: RawTable,
    grid: Grid,
    found: Found,
    opts: ReadOptions,
    names: tuple[str, str | None],
    extra: dict[str, NDArray[np.float64]],
) -> Dataset:
    """The :class:`Dataset` and its :class:`ReadReport`, logged."""
    report = _report(table, grid, found, opts)
    _log(report)
    y_eng = grid.values[1] if len(grid.values) > 1 else None
    return Dataset(
        u=found.in_map.normalise(grid.values[0]),
        y=None if y_eng is None else found.out_map.normalise(y_eng),
        dt=found.dt,
        input_name=names[0],
        output_name=names[1] or str(opts.output_col or DEFAULT_OUTPUT),
        input_map=found.in_map,
        output_map=found.out_map,
        time_s=grid.time,
        segments=grid.segments,
        source=table.source,
        extra=extra,
        report=report,
    )


def _report(table: RawTable, grid: Grid, f: Found, opts: ReadOptions) -> ReadReport:
    segs = grid.segments
    gaps = tuple(
        (float(grid.time[a - 1]), float(grid.time[b]))
        for (_, a), (b, _) in itertools.pairwise(segs)
    )
    notes = list(f.notes)
    if table.blank_rows:
        notes.append(f"{table.blank_rows} blank lines skipped")
    units = {"input": f.in_map.unit}
    if "output" in f.columns:
        units["output"] = f.out_map.unit
    return ReadReport(
        source=table.source,
        file_format=table.file_format,
        layout=f.layout,
        rows=table.n_rows,
        samples=int(grid.time.size),
        dt=f.dt,
        dt_source=f.dt_source,
        resampled=grid.resampled,
        resample_policy=opts.resample,
        max_gap_s=max_gap_s(opts, f.dt),
        filled=grid.filled,
        duplicates=f.n_dup,
        duplicate_policy=opts.duplicates,
        missing=f.missing,
        status_counts=f.status,
        rows_without_time=f.rows_without_time,
        gaps=gaps,
        segments=segs,
        time_start=f.time_start,
        time_kind=f.time_kind,
        columns=f.columns,
        units=units,
        delimiter=delimiter_name(table.delimiter) if table.delimiter else None,
        decimal=table.decimal,
        header_line=table.header_line,
        skipped_lines=table.skipped_lines,
        notes=tuple(notes),
        time_first_s=float(grid.time[0]) if grid.time.size else None,
    )


def _log(r: ReadReport) -> None:
    if r.resampled:
        logger.info(
            "%s: resampled to %g s (%s, gaps over %g s split): %d samples, %d bridged, "
            "%d segments",
            r.source, r.dt, r.resample_policy, r.max_gap_s, r.samples, r.filled,
            len(r.segments),
        )  # fmt: skip
    if r.n_missing:
        logger.info("%s: %d missing cells (%s)", r.source, r.n_missing, r.status_counts)
    if r.duplicates:
        logger.info("%s: %d repeated time stamps (kept %s)", r.source, r.duplicates,
                    r.duplicate_policy)  # fmt: skip
