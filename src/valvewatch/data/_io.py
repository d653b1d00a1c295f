"""Reading and writing valve records.

:func:`read_dataset` turns a CSV (comma, semicolon or tab), Parquet or MATLAB file,
in wide (one column per signal) or long (tag, time, value) layout, into one
:class:`Dataset`: units mapped to 0..1, missing values and historian status texts
counted, irregular stamps put on a fixed grid, gaps splitting the record into
segments. Every problem with the file is a :class:`DataError` that names the file
and, where it applies, the line and the column.
"""

from __future__ import annotations

import itertools
import logging
import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from .._atomic import atomic_path
from .._errors import DataError
from ._columns import UNIT_RANGES, find_column, missing_column_message, normalise_unit, unit_of
from ._dataset import Dataset, Mapping
from ._mat import read_mat_table
from ._missing import numeric_column
from ._parquet import read_parquet_table
from ._report import ReadReport
from ._table import RawTable
from ._text import delimiter_name, read_text_table
from ._time import (
    DUPLICATE_POLICIES,
    RESAMPLE_POLICIES,
    Grid,
    dedupe,
    is_regular,
    parse_time,
    regularise,
    resample_one,
)

__all__ = [
    "DEFAULT_INPUT",
    "DEFAULT_INPUT_RANGE",
    "DEFAULT_OUTPUT",
    "DEFAULT_OUTPUT_RANGE",
    "DEFAULT_TIME",
    "LAYOUTS",
    "read_dataset",
    "read_raw_table",
    "read_table",
    "write_dataset",
    "write_table",
]

logger = logging.getLogger(__name__)

DEFAULT_TIME = "time_s"
DEFAULT_INPUT = "pressure_kpa"
DEFAULT_OUTPUT = "position"
DEFAULT_INPUT_RANGE = (20.0, 100.0)
DEFAULT_OUTPUT_RANGE = (0.0, 1.0)
#: Default longest bridged step, in sample times.
DEFAULT_MAX_GAP_SAMPLES = 3.0
LAYOUTS = ("auto", "wide", "long")

TEXT_SUFFIXES = (".csv", ".txt", ".tsv", ".tab", ".dat")
PARQUET_SUFFIXES = (".parquet", ".pq")
MAT_SUFFIXES = (".mat",)

_TIME_NAMES = ("time", "timestamp", "datetime", "date_time", "date", "t", "t_s", "zeit", "ts")
_TAG_NAMES = ("tag", "tagname", "tag_name", "name", "point", "pointname", "signal", "item")
_VALUE_NAMES = ("value", "val", "v", "wert")
_QUALITY_NAMES = ("quality", "status", "q")
_GOOD_QUALITY = frozenset({"good", "ok", "g", "valid", "192", "0", "good (192)", ""})


def _check_path(path: str | os.PathLike[str]) -> tuple[Path, str]:
    p = Path(path)
    name = str(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise DataError(f"{name}: no such file") from None
    except PermissionError:
        raise DataError(f"{name}: cannot be opened (permission denied)") from None
    except OSError as exc:
        raise DataError(f"{name}: cannot be opened ({exc.strerror or exc})") from None
    if p.is_dir():
        raise DataError(f"{name}: is a folder, not a data file")
    if not p.is_file():
        raise DataError(f"{name}: is not a regular file")
    ext = p.suffix.lower()
    if ext not in TEXT_SUFFIXES + PARQUET_SUFFIXES + MAT_SUFFIXES:
        raise DataError(
            f"{name}: unsupported file type '{ext or '(none)'}'; use .csv (or .txt, .tsv), "
            ".parquet or .mat"
        )
    if st.st_size == 0:
        raise DataError(f"{name}: the file is empty")
    return p, name


def read_raw_table(
    path: str | os.PathLike[str],
    *,
    delimiter: str | None = None,
    decimal: str | None = None,
    mat_var: str | None = None,
    mat_channels: str = "auto",
) -> RawTable:
    """Read the cells of a data file, choosing the reader by the file's suffix.

    Raises
    ------
    DataError
        No such file, a folder, an empty file, an unsupported suffix, or content that
        the format's reader rejects.
    """
    p, name = _check_path(path)
    if delimiter is not None and (len(delimiter) != 1 or delimiter in "\r\n\"'"):
        raise DataError(f"--delimiter: expected one character (',', ';', 'tab'); got {delimiter!r}")
    if decimal is not None and decimal not in (".", ","):
        raise DataError(f"--decimal: expected '.' or ','; got {decimal!r}")
    ext = p.suffix.lower()
    try:
        if ext in PARQUET_SUFFIXES:
            return read_parquet_table(p, name)
        if ext in MAT_SUFFIXES:
            return read_mat_table(p, name, variable=mat_var, channels=mat_channels)
        return read_text_table(p, name, delimiter=delimiter, decimal=decimal)
    except PermissionError:
        raise DataError(f"{name}: cannot be opened (permission denied)") from None
    except OSError as exc:
        raise DataError(f"{name}: cannot be read ({exc.strerror or exc})") from None


def read_table(path: str | os.PathLike[str], **options: str | None) -> pd.DataFrame:
    """Read a CSV, Parquet or MATLAB file into a data frame labelled by the header's names.

    ``options`` are those of :func:`read_raw_table` (``delimiter``, ``decimal``,
    ``mat_var``, ``mat_channels``).
    """
    table = read_raw_table(path, **options)  # type: ignore[arg-type]
    df = table.frame.copy()
    df.columns = list(table.names)
    return df.reset_index(drop=True)


def _range_check(
    values: NDArray[np.float64],
    m: Mapping,
    table: RawTable,
    col: int,
    rows: NDArray[np.int64],
    option: str,
) -> None:
    lo, hi = min(m.low, m.high), max(m.low, m.high)
    tol = 1e-9 * (hi - lo)
    with np.errstate(invalid="ignore"):
        out = np.flatnonzero((values < lo - tol) | (values > hi + tol))
    if out.size:
        k = int(out[0])
        raise DataError(
            f"{table.source}: column {table.label(col)} has {out.size} values outside "
            f"{m.describe()} (first at {table.where(rows[k])}: {values[k]:g}); use {option} "
            "LO,HI to declare its range"
        )


def _mapping(
    given: tuple[float, float] | None, unit_opt: str | None, name: str, default_unit: str
) -> Mapping:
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


def _find_time(table: RawTable, time_col: str | int | None) -> int | None:
    if time_col is None:
        return None
    pos = find_column(table, time_col, "--time-col")
    if pos is not None:
        return pos
    if time_col != DEFAULT_TIME:
        raise DataError(missing_column_message(table, time_col, "--time-col"))
    if not table.has_header:
        return None
    for cand in _TIME_NAMES:
        hits = [i for i, n in enumerate(table.names) if n.strip().lower() == cand]
        if len(hits) == 1:
            return hits[0]
    return None


def _check_options(
    layout: str, duplicates: str, resample: str, max_gap: float | None, dt: float | None
) -> None:
    if layout not in LAYOUTS:
        raise DataError(f"--layout: expected one of {', '.join(LAYOUTS)}; got {layout!r}")
    if duplicates not in DUPLICATE_POLICIES:
        raise DataError(
            f"--duplicates: expected one of {', '.join(DUPLICATE_POLICIES)}; got {duplicates!r}"
        )
    if resample not in RESAMPLE_POLICIES:
        raise DataError(
            f"--resample: expected one of {', '.join(RESAMPLE_POLICIES)}; got {resample!r}"
        )
    if max_gap is not None and not (np.isfinite(max_gap) and max_gap > 0):
        raise DataError(f"--max-gap: the longest bridged step must be positive; got {max_gap!r}")
    if dt is not None and not (np.isfinite(dt) and dt > 0):
        raise DataError(f"--dt: the sample time must be a positive number of seconds; got {dt!r}")


def _median_step(t: NDArray[np.float64], source: str) -> float:
    step = np.diff(t)
    step = step[step > 0]
    if step.size == 0:
        raise DataError(f"{source}: one sample time gives no sample time; use --dt")
    # 12 significant digits: float stamps such as k * 0.1 differ from dt by rounding only
    return float(f"{float(np.median(step)):.12g}")


def _signal(
    table: RawTable,
    col: int,
    rows: NDArray[np.bool_] | None,
    missing_values: Iterable[str],
    status: dict[str, int],
    what: str,
) -> tuple[NDArray[np.float64], int]:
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


def read_dataset(
    path: str | os.PathLike[str],
    *,
    input_col: str | int = DEFAULT_INPUT,
    output_col: str | int | None = DEFAULT_OUTPUT,
    time_col: str | int | None = DEFAULT_TIME,
    input_range: tuple[float, float] | None = None,
    output_range: tuple[float, float] | None = None,
    dt: float | None = None,
    require_output: bool = True,
    input_unit: str | None = None,
    output_unit: str | None = None,
    layout: str = "auto",
    tag_col: str | int | None = None,
    value_col: str | int | None = None,
    quality_col: str | int | None = None,
    delimiter: str | None = None,
    decimal: str | None = None,
    mat_var: str | None = None,
    mat_channels: str = "auto",
    max_gap: float | None = None,
    resample: str = "linear",
    duplicates: str = "last",
    missing_values: Iterable[str] = (),
    time_format: str | None = None,
) -> Dataset:
    """Read one valve record from a CSV, Parquet or MATLAB file.

    Parameters
    ----------
    path : path-like
        The file: ``.csv``, ``.txt`` or ``.tsv`` (comma, semicolon or tab separated,
        detected from the first lines; decimal point or comma), ``.parquet``, or
        ``.mat``.
    input_col, output_col, time_col : str or int
        Columns of the valve input, the stem position and the time, by name or by
        0-based position. A name also matches ignoring case, without a bracketed unit
        (``CV`` finds ``CV [%]``) or as the last part of a tag (``PV`` finds
        ``FIC101.PV``). In a long table they are tag names. If the default
        ``time_s`` is absent, a column named ``time``, ``timestamp``, ``t`` ... is
        used; without any time column ``dt`` is needed. ``time_col=None`` ignores
        time stamps.
    input_range, output_range : (float, float), optional
        Engineering values that map to 0 and 1; reversed ranges (``100,0`` for a
        valve reported as % closing) are allowed. By default from the unit: kPa
        20..100, bar 0.2..1, psi 3..15, mA 4..20, % 0..100, fraction 0..1 (the input
        defaults to kPa, the output to fraction).
    dt : float, optional
        Sample time, s. By default the median step of the time stamps; if given and
        different, the record is resampled to it.
    require_output : bool
        If False, a file without the output column gives a record with ``y=None``.
    input_unit, output_unit : str, optional
        The unit (``kPa``, ``bar``, ``psi``, ``mA``, ``%``, ``fraction``) when the
        header does not say it.
    layout : {"auto", "wide", "long"}
        ``long``: rows of (tag, time, value); ``auto`` reads a long table when the
        input column is not a column but a tag of the tag column.
    tag_col, value_col, quality_col : str or int, optional
        Columns of a long table (found by name when not given: ``tag``/``name``,
        ``value``, ``quality``/``status``). Rows whose quality is not good are missing.
    delimiter, decimal : str, optional
        Force the text delimiter (one character) or the decimal mark (``.`` or ``,``).
    mat_var : str, optional
        The MATLAB variable to read.
    mat_channels : {"auto", "rows", "columns"}
        Whether MATLAB channels are rows or columns of the matrix (auto: the shorter side).
    max_gap : float, optional
        Longest step between two valid samples, s, that is bridged when resampling
        (default: 3 sample times); longer gaps split the record into segments.
    resample : {"linear", "previous"}
        Value between two samples: linear interpolation, or the earlier sample.
    duplicates : {"last", "first", "mean", "error"}
        What to do with rows whose time stamp repeats.
    missing_values : iterable of str
        More texts to read as missing (besides empty, NaN and historian statuses).
    time_format : str, optional
        ``strftime`` format of date-time stamps when they are not ISO 8601.

    Returns
    -------
    Dataset
        With :attr:`Dataset.report` saying what was found and done.

    Raises
    ------
    DataError
        With the file name and the column, line or option that is wrong.
    """
    _check_options(layout, duplicates, resample, max_gap, dt)
    table = read_raw_table(
        path, delimiter=delimiter, decimal=decimal, mat_var=mat_var, mat_channels=mat_channels
    )
    name = table.source
    if len(table.frame) == 0:
        what = "a header but no data rows" if table.file_format != "mat" else "no samples"
        raise DataError(f"{name}: the file has {what}")
    in_pos = find_column(table, input_col, "--input-col")
    if layout == "long" or (layout == "auto" and in_pos is None and table.has_header):
        long = _long_columns(table, tag_col, value_col, quality_col, explicit=layout == "long")
        if long is not None:
            return _read_long(
                table, long, input_col=input_col, output_col=output_col, time_col=time_col,
                input_range=input_range, output_range=output_range, dt=dt,
                require_output=require_output, input_unit=input_unit, output_unit=output_unit,
                max_gap=max_gap, resample=resample, duplicates=duplicates,
                missing_values=tuple(missing_values), time_format=time_format,
            )  # fmt: skip
    if in_pos is None:
        raise DataError(missing_column_message(table, input_col, "--input-col"))
    out_pos = None
    if output_col is not None:
        out_pos = find_column(table, output_col, "--output-col")
        if out_pos is None and require_output:
            raise DataError(missing_column_message(table, output_col, "--output-col"))
    if out_pos is not None and out_pos == in_pos:
        raise DataError(
            f"{name}: --input-col and --output-col both name column {table.label(in_pos)}"
        )
    time_pos = _find_time(table, time_col)
    if time_pos is not None and time_pos in (in_pos, out_pos):
        raise DataError(f"{name}: the time column {table.label(time_pos)} is also a signal column")
    in_map = _mapping(input_range, input_unit, table.names[in_pos], "kPa")
    out_map = _mapping(
        output_range, output_unit, table.names[out_pos] if out_pos is not None else "", "fraction"
    )
    status: dict[str, int] = {}
    missing: dict[str, int] = {}
    cols = [in_pos] + ([out_pos] if out_pos is not None else [])
    roles = ["input", "output"]
    vals = []
    for role, c in zip(roles, cols, strict=False):
        v, n_miss = _signal(table, c, None, missing_values, status, role)
        missing[table.names[c]] = n_miss
        vals.append(v)
    row_ids = table.frame.index.to_numpy(dtype=np.int64)
    for v, c, opt, m in zip(
        vals, cols, ("--input-range", "--output-range"), (in_map, out_map), strict=False
    ):
        _range_check(v, m, table, c, row_ids, opt)
    notes = list(table.notes)
    rows_without_time = 0
    n_dup = 0
    time_kind, time_start = "index", None
    if time_pos is not None:
        pt = parse_time(table, time_pos, time_format=time_format)
        time_kind, time_start = pt.kind, pt.start
        t = pt.seconds
        has_t = ~np.isnan(t)
        rows_without_time = int(t.size - np.count_nonzero(has_t))
        sel = None
        if rows_without_time:
            if rows_without_time == t.size:
                raise DataError(f"{name}: time column {table.label(time_pos)} has no values")
            sel = np.flatnonzero(has_t)
            t, vals, row_ids = t[sel], [v[sel] for v in vals], row_ids[sel]
        t, vals, row_ids, n_dup = dedupe(
            t, vals, row_ids, policy=duplicates, table=table, time_label=table.label(time_pos)
        )
        dt_est = _median_step(t, name) if dt is None or t.size > 1 else dt
        dt_use = float(dt) if dt is not None else dt_est
        dt_source = "given" if dt is not None else "median time step"
    else:
        if dt is None:
            raise DataError(
                f"{name}: no time column '{time_col}'; name it with --time-col or give the "
                "sample time with --dt"
            )
        dt_use, dt_source = float(dt), "given"
        t = np.arange(len(table.frame), dtype=np.float64) * dt_use
    gap = float(max_gap) if max_gap is not None else DEFAULT_MAX_GAP_SAMPLES * dt_use
    complete = all(not np.isnan(v).any() for v in vals)
    if complete and is_regular(t, dt_use):
        grid = Grid(t, vals, ((0, t.size),), False, 0, None, None)
    else:
        series = [(t[~np.isnan(v)], v[~np.isnan(v)]) for v in vals]
        grid = regularise(series, dt=dt_use, max_gap=gap, policy=resample, source=name)
    done = {c: v for c, v in zip(cols, grid.values, strict=True)}
    if time_pos is not None:
        done[time_pos] = grid.time
    extra = _extra(table, grid, t, row_ids, dt_use, gap, resample, done)
    u_eng = grid.values[0]
    y_eng = grid.values[1] if len(grid.values) > 1 else None
    columns = {"input": table.names[in_pos]}
    if out_pos is not None:
        columns["output"] = table.names[out_pos]
    if time_pos is not None:
        columns["time"] = table.names[time_pos]
    report = _report(
        table, "wide", grid, dt_use, dt_source, resample, gap, n_dup, duplicates, missing,
        status, rows_without_time, time_start, time_kind, columns, in_map, out_map, notes,
    )  # fmt: skip
    _log(report)
    return Dataset(
        u=in_map.normalise(u_eng),
        y=None if y_eng is None else out_map.normalise(y_eng),
        dt=dt_use,
        input_name=table.names[in_pos],
        output_name=table.names[out_pos]
        if out_pos is not None
        else str(output_col or DEFAULT_OUTPUT),
        input_map=in_map,
        output_map=out_map,
        time_s=grid.time,
        segments=grid.segments,
        source=name,
        extra=extra,
        report=report,
    )


def _extra(
    table: RawTable,
    grid: Grid,
    t: NDArray[np.float64],
    row_ids: NDArray[np.int64],
    dt: float,
    gap: float,
    policy: str,
    done: dict[int, NDArray[np.float64]],
) -> dict[str, NDArray[np.float64]]:
    """The file's columns aligned with the samples (numeric ones only when resampled).

    ``done`` holds the columns already on the grid (the signals, the time).
    """
    out: dict[str, NDArray[np.float64]] = {}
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
        g, _ = resample_one(t[ok], v[ok], grid.grid, dt=dt, max_gap=gap, policy=policy)
        out[n] = g[grid.keep]
    return out


def _report(
    table: RawTable,
    layout: str,
    grid: Grid,
    dt: float,
    dt_source: str,
    policy: str,
    gap: float,
    n_dup: int,
    dup_policy: str,
    missing: dict[str, int],
    status: dict[str, int],
    rows_without_time: int,
    time_start: str | None,
    time_kind: str,
    columns: dict[str, str],
    in_map: Mapping,
    out_map: Mapping,
    notes: list[str],
) -> ReadReport:
    segs = grid.segments
    gaps = tuple(
        (float(grid.time[a - 1]), float(grid.time[b]))
        for (_, a), (b, _) in itertools.pairwise(segs)
    )
    if table.blank_rows:
        notes.append(f"{table.blank_rows} blank lines skipped")
    units = {"input": in_map.unit}
    if "output" in columns:
        units["output"] = out_map.unit
    return ReadReport(
        source=table.source,
        file_format=table.file_format,
        layout=layout,
        rows=len(table.frame),
        samples=int(grid.time.size),
        dt=dt,
        dt_source=dt_source,
        resampled=grid.resampled,
        resample_policy=policy,
        max_gap_s=gap,
        filled=grid.filled,
        duplicates=n_dup,
        duplicate_policy=dup_policy,
        missing=missing,
        status_counts=status,
        rows_without_time=rows_without_time,
        gaps=gaps,
        segments=segs,
        time_start=time_start,
        time_kind=time_kind,
        columns=columns,
        units=units,
        delimiter=delimiter_name(table.delimiter) if table.delimiter else None,
        decimal=table.decimal,
        header_line=table.header_line,
        skipped_lines=table.skipped_lines,
        notes=tuple(notes),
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


def _auto_col(
    table: RawTable, given: str | int | None, names: tuple[str, ...], option: str
) -> int | None:
    if given is not None:
        pos = find_column(table, given, option)
        if pos is None:
            raise DataError(missing_column_message(table, given, option))
        return pos
    for cand in names:
        hits = [i for i, n in enumerate(table.names) if n.strip().lower() == cand]
        if len(hits) == 1:
            return hits[0]
    return None


def _long_columns(
    table: RawTable,
    tag_col: str | int | None,
    value_col: str | int | None,
    quality_col: str | int | None,
    *,
    explicit: bool,
) -> tuple[int, int, int | None] | None:
    tag = _auto_col(table, tag_col, _TAG_NAMES, "--tag-col")
    value = _auto_col(table, value_col, _VALUE_NAMES, "--value-col")
    if tag is None or value is None:
        if explicit:
            which = "--tag-col" if tag is None else "--value-col"
            raise DataError(
                f"{table.source}: a long table needs a tag and a value column; none found for "
                f"{which} (columns are {', '.join(repr(n) for n in table.names[:12])})"
            )
        return None
    quality = _auto_col(table, quality_col, _QUALITY_NAMES, "--quality-col")
    return tag, value, quality


def _find_tag(tags: pd.Series, spec: str | int, option: str, table: RawTable, tag_col: int) -> str:
    unique = list(pd.unique(tags.dropna()))
    want = str(spec).strip()
    for rule in (
        lambda n: n == want,
        lambda n: n.lower() == want.lower(),
        lambda n: n.split(".")[-1].lower() == want.lower(),
    ):
        hits = [n for n in unique if rule(str(n))]
        if len(hits) == 1:
            return str(hits[0])
        if len(hits) > 1:
            raise DataError(
                f"{table.source}: {option} '{spec}' matches {len(hits)} tags "
                f"({', '.join(repr(h) for h in hits[:6])}); give the full tag"
            )
    shown = ", ".join(repr(str(n)) for n in unique[:12])
    raise DataError(
        f"{table.source}: no tag '{spec}' for {option} in column {table.label(tag_col)} "
        f"(tags are {shown})"
    )


def _read_long(
    table: RawTable,
    cols: tuple[int, int, int | None],
    *,
    input_col: str | int,
    output_col: str | int | None,
    time_col: str | int | None,
    input_range: tuple[float, float] | None,
    output_range: tuple[float, float] | None,
    dt: float | None,
    require_output: bool,
    input_unit: str | None,
    output_unit: str | None,
    max_gap: float | None,
    resample: str,
    duplicates: str,
    missing_values: tuple[str, ...],
    time_format: str | None,
) -> Dataset:
    name = table.source
    tag_pos, value_pos, quality_pos = cols
    time_pos = _find_time(table, time_col)
    if time_pos is None:
        raise DataError(
            f"{name}: a long (tag, time, value) table needs a time column; name it with --time-col"
        )
    tags = table.frame[tag_pos].astype("string").str.strip()
    in_tag = _find_tag(tags, input_col, "--input-col", table, tag_pos)
    out_tag = None
    if output_col is not None:
        try:
            out_tag = _find_tag(tags, output_col, "--output-col", table, tag_pos)
        except DataError:
            if require_output:
                raise
    if out_tag == in_tag:
        raise DataError(f"{name}: --input-col and --output-col both name tag '{in_tag}'")
    pt = parse_time(table, time_pos, time_format=time_format)
    in_map = _mapping(input_range, input_unit, in_tag, "kPa")
    out_map = _mapping(output_range, output_unit, out_tag or "", "fraction")
    status: dict[str, int] = {}
    missing: dict[str, int] = {}
    series = []
    n_dup = 0
    rows_without_time = 0
    all_rows = table.frame.index.to_numpy(dtype=np.int64)
    for tag, m, opt, role in (
        (in_tag, in_map, "--input-range", "input"),
        (out_tag, out_map, "--output-range", "output"),
    ):
        if tag is None:
            continue
        mask = (tags == tag).fillna(False).to_numpy(dtype=bool)
        v, n_miss = _signal(table, value_pos, mask, missing_values, status, f"{role} tag '{tag}'")
        if quality_pos is not None:
            q = table.frame[quality_pos][mask].astype("string").str.strip().str.lower().fillna("")
            bad_q = ~q.isin(_GOOD_QUALITY).to_numpy(dtype=bool) & ~np.isnan(v)
            if bad_q.any():
                for label, n in (
                    table.frame[quality_pos][mask][bad_q].astype("string").value_counts().items()
                ):
                    status[str(label)] = status.get(str(label), 0) + int(n)
                v = np.where(bad_q, np.nan, v)
                n_miss += int(bad_q.sum())
        missing[tag] = n_miss
        rows = all_rows[mask]
        _range_check(v, m, table, value_pos, rows, opt)
        t = pt.seconds[mask]
        has_t = ~np.isnan(t)
        rows_without_time += int(t.size - has_t.sum())
        t, (v,), rows, nd = dedupe(
            t[has_t], [v[has_t]], rows[has_t], policy=duplicates, table=table,
            time_label=f"{table.label(time_pos)} (tag '{tag}')",
        )  # fmt: skip
        n_dup += nd
        ok = ~np.isnan(v)
        if not ok.any():
            raise DataError(f"{name}: tag '{tag}' has no values with a time stamp")
        series.append((t[ok], v[ok]))
    if dt is None:
        dt_use, dt_source = _median_step(series[0][0], name), "median time step"
    else:
        dt_use, dt_source = float(dt), "given"
    gap = float(max_gap) if max_gap is not None else DEFAULT_MAX_GAP_SAMPLES * dt_use
    t_in = series[0][0]
    same = all(s[0].shape == t_in.shape and np.array_equal(s[0], t_in) for s in series)
    if same and is_regular(t_in, dt_use) and sum(missing.values()) == 0:
        grid = Grid(t_in, [s[1] for s in series], ((0, t_in.size),), False, 0, None, None)
    else:
        grid = regularise(series, dt=dt_use, max_gap=gap, policy=resample, source=name)
    columns = {"input": in_tag, "tag": table.names[tag_pos], "value": table.names[value_pos],
               "time": table.names[time_pos]}  # fmt: skip
    if out_tag is not None:
        columns["output"] = out_tag
    report = _report(
        table, "long", grid, dt_use, dt_source, resample, gap, n_dup, duplicates, missing,
        status, rows_without_time, pt.start, pt.kind, columns, in_map, out_map, list(table.notes),
    )  # fmt: skip
    _log(report)
    y_eng = grid.values[1] if len(grid.values) > 1 else None
    return Dataset(
        u=in_map.normalise(grid.values[0]),
        y=None if y_eng is None else out_map.normalise(y_eng),
        dt=dt_use,
        input_name=in_tag,
        output_name=out_tag or str(output_col or DEFAULT_OUTPUT),
        input_map=in_map,
        output_map=out_map,
        time_s=grid.time,
        segments=grid.segments,
        source=name,
        extra={},
        report=report,
    )


def write_table(df: pd.DataFrame, path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
    """Write a CSV or Parquet file atomically (a temporary file, then a rename).

    With ``overwrite=False`` an existing file is never replaced.
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in (".csv", ".parquet"):
        raise DataError(
            f"{path}: unsupported output type '{ext or '(none)'}'; use .csv or .parquet"
        )
    if p.exists() and (p.is_dir() or not overwrite):
        raise DataError(f"{path}: already exists; choose another name or remove it first")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise DataError(f"{path}: the folder {parent} does not exist")
    with atomic_path(p) as tmp:
        if ext == ".csv":
            df.to_csv(tmp, index=False, float_format="%.10g")
        else:
            df.to_parquet(tmp, index=False)


def write_dataset(ds: Dataset, path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
    """Write a record with its time, input and output in engineering units."""
    assert ds.time_s is not None
    cols: dict[str, NDArray[np.float64]] = {DEFAULT_TIME: ds.time_s, ds.input_name: ds.input_eng}
    if ds.y is not None:
        cols[ds.output_name] = ds.output_eng
    write_table(pd.DataFrame(cols), path, overwrite=overwrite)
