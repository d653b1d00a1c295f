"""Reading and writing valve records: CSV and Parquet tables with a header."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from .._errors import DataError
from ._dataset import Dataset, Mapping

__all__ = [
    "DEFAULT_INPUT",
    "DEFAULT_OUTPUT",
    "DEFAULT_TIME",
    "read_dataset",
    "read_table",
    "write_dataset",
    "write_table",
]

DEFAULT_TIME = "time_s"
DEFAULT_INPUT = "pressure_kpa"
DEFAULT_OUTPUT = "position"
DEFAULT_INPUT_RANGE = (20.0, 100.0)
DEFAULT_OUTPUT_RANGE = (0.0, 1.0)


def read_table(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read a CSV or Parquet file into a data frame, with errors that name the file."""
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise DataError(f"{name}: no such file")
    if p.is_dir():
        raise DataError(f"{name}: is a folder, not a data file")
    ext = p.suffix.lower()
    try:
        if ext == ".parquet":
            return pd.read_parquet(p)
        if ext in (".csv", ".txt", ".tsv"):
            if p.stat().st_size == 0:
                raise DataError(f"{name}: the file is empty")
            return pd.read_csv(
                p, sep=None if ext != ".csv" else ",", engine="c" if ext == ".csv" else "python"
            )
    except DataError:
        raise
    except (
        pd.errors.ParserError,
        pd.errors.EmptyDataError,
        UnicodeDecodeError,
        OSError,
        ValueError,
    ) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DataError(f"{name}: cannot be read as a table ({first})") from exc
    raise DataError(f"{name}: unsupported file type '{ext or '(none)'}'; use .csv or .parquet")


def _numeric_column(df: pd.DataFrame, col: str, name: str) -> NDArray[np.float64]:
    if col not in df.columns:
        have = ", ".join(repr(str(c)) for c in df.columns[:12])
        raise DataError(f"{name}: no column '{col}' (columns are {have})")
    s = df[col]
    if isinstance(s, pd.DataFrame):
        raise DataError(f"{name}: more than one column is named '{col}'")
    values = pd.to_numeric(s, errors="coerce").to_numpy(dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        row = int(bad[0])
        cell = s.iloc[row]
        what = "missing or NaN" if pd.isna(cell) else f"not a number ({str(cell)!r})"
        raise DataError(
            f"{name}: column '{col}' has {bad.size} unusable values; first at data row "
            f"{row + 1}: {what}"
        )
    return values


def _check_range(values: NDArray[np.float64], m: Mapping, col: str, name: str, opt: str) -> None:
    lo, hi = min(m.low, m.high), max(m.low, m.high)
    tol = 1e-9 * (hi - lo)
    out = np.flatnonzero((values < lo - tol) | (values > hi + tol))
    if out.size:
        raise DataError(
            f"{name}: column '{col}' has {out.size} values outside {m.describe()} (first at data "
            f"row {int(out[0]) + 1}: {values[out[0]]:g}); use {opt} LO,HI to declare its range"
        )


def read_dataset(
    path: str | os.PathLike[str],
    *,
    input_col: str = DEFAULT_INPUT,
    output_col: str | None = DEFAULT_OUTPUT,
    time_col: str | None = DEFAULT_TIME,
    input_range: tuple[float, float] = DEFAULT_INPUT_RANGE,
    output_range: tuple[float, float] = DEFAULT_OUTPUT_RANGE,
    dt: float | None = None,
    require_output: bool = True,
) -> Dataset:
    """Read one valve record from a CSV or Parquet file.

    Parameters
    ----------
    path : path-like
        The file; ``.csv`` or ``.parquet``.
    input_col, output_col, time_col : str
        Column names of the input, the stem position and the time in seconds.
        ``time_col=None`` (or a file without it) needs ``dt``.
    input_range, output_range : (float, float)
        Engineering values that map to 0 and 1 (reversed ranges are allowed).
    dt : float, optional
        Sample time, s; taken from the time column when not given.
    require_output : bool
        If False, a file without the output column gives a record with ``y=None``.

    Raises
    ------
    DataError
        With the file name and the column, row or option that is wrong.
    """
    name = str(path)
    df = read_table(path)
    if len(df) == 0:
        raise DataError(f"{name}: the file has a header but no data rows")
    in_map = Mapping(float(input_range[0]), float(input_range[1]), _unit_of(input_col))
    out_map = Mapping(float(output_range[0]), float(output_range[1]), _unit_of(output_col or ""))
    u_eng = _numeric_column(df, input_col, name)
    _check_range(u_eng, in_map, input_col, name, "--input-range")
    y = None
    if output_col is not None and (require_output or output_col in df.columns):
        y_eng = _numeric_column(df, output_col, name)
        _check_range(y_eng, out_map, output_col, name, "--output-range")
        y = out_map.normalise(y_eng)
    time = None
    if time_col is not None and time_col in df.columns:
        time = _numeric_column(df, time_col, name)
        steps = np.diff(time)
        if steps.size and np.any(steps <= 0):
            row = int(np.flatnonzero(steps <= 0)[0]) + 2
            raise DataError(
                f"{name}: column '{time_col}' is not increasing (data row {row}: "
                f"{time[row - 1]:g} after {time[row - 2]:g})"
            )
        if dt is None:
            if steps.size == 0:
                raise DataError(f"{name}: one sample gives no sample time; use --dt")
            dt = float(np.median(steps))
            if np.max(np.abs(steps - dt)) > 1e-6 * max(dt, 1e-12) + 1e-9:
                raise DataError(
                    f"{name}: column '{time_col}' is not evenly spaced (steps from "
                    f"{steps.min():g} to {steps.max():g} s)"
                )
    elif dt is None:
        raise DataError(f"{name}: no time column '{time_col}'; give the sample time with --dt")
    if not (np.isfinite(dt) and dt > 0):
        raise DataError(f"--dt: the sample time must be a positive number of seconds; got {dt}")
    return Dataset(
        u=in_map.normalise(u_eng),
        y=y,
        dt=float(dt),
        input_name=input_col,
        output_name=output_col or DEFAULT_OUTPUT,
        input_map=in_map,
        output_map=out_map,
        time_s=time,
        source=name,
        extra={str(c): df[c].to_numpy() for c in df.columns},
    )


def _unit_of(col: str) -> str:
    low = col.lower()
    for key, unit in (("kpa", "kPa"), ("ma", "mA"), ("pct", "%"), ("%", "%")):
        if low.endswith(key):
            return unit
    return ""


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
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=parent)
    os.close(fd)
    try:
        if ext == ".csv":
            df.to_csv(tmp, index=False, float_format="%.10g")
        else:
            df.to_parquet(tmp, index=False)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_dataset(ds: Dataset, path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
    """Write a record with its time, input and output in engineering units."""
    assert ds.time_s is not None
    cols: dict[str, NDArray[np.float64]] = {DEFAULT_TIME: ds.time_s, ds.input_name: ds.input_eng}
    if ds.y is not None:
        cols[ds.output_name] = ds.output_eng
    write_table(pd.DataFrame(cols), path, overwrite=overwrite)
