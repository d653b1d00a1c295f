"""Reading and writing valve records.

:func:`read_dataset` turns a CSV (comma, semicolon or tab), Parquet or MATLAB file,
in wide (one column per signal) or long (tag, time, value) layout, into one
:class:`Dataset`: units mapped to 0..1, missing values and historian status texts
counted, irregular stamps put on a fixed grid, gaps splitting the record into
segments. How to read it is one :class:`ReadOptions`. Every problem with the file
is a :class:`DataError` that names the file and, where it applies, the line, the
column and the option (by its Python name).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._atomic import atomic_path
from .._errors import DataError
from ._columns import find_column
from ._dataset import Dataset
from ._long import long_columns, read_long
from ._mat import read_mat_table
from ._options import (
    DEFAULT_INPUT,
    DEFAULT_INPUT_RANGE,
    DEFAULT_MAX_GAP_SAMPLES,
    DEFAULT_OUTPUT,
    DEFAULT_OUTPUT_RANGE,
    DEFAULT_TIME,
    LAYOUTS,
    ReadOptions,
    read_options,
)
from ._parquet import read_parquet_table
from ._table import RawTable
from ._text import read_text_table
from ._wide import read_wide

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DEFAULT_INPUT",
    "DEFAULT_INPUT_RANGE",
    "DEFAULT_MAX_GAP_SAMPLES",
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

TEXT_SUFFIXES = (".csv", ".txt", ".tsv", ".tab", ".dat")
#: Per file format, the options for a file read with the default columns (registered by
#: the format's module: ``_loop`` for the PROCESSDATA loop export).
FORMAT_DEFAULTS: dict[str, Callable[[RawTable, ReadOptions], ReadOptions]] = {}
PARQUET_SUFFIXES = (".parquet", ".pq")
MAT_SUFFIXES = (".mat",)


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

    The options are those of :class:`ReadOptions` of the same names.

    Raises
    ------
    DataError
        No such file, a folder, an empty file, an unsupported suffix, or content that
        the format's reader rejects.
    ParameterError
        An option outside what it accepts.
    """
    ReadOptions(delimiter=delimiter, decimal=decimal, mat_var=mat_var, mat_channels=mat_channels)
    p, name = _check_path(path)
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


def read_dataset(
    path: str | os.PathLike[str],
    options: ReadOptions | None = None,
    *,
    require_output: bool = True,
    **changes: Any,
) -> Dataset:
    """Read one valve record from a CSV, Parquet or MATLAB file.

    Parameters
    ----------
    path : path-like
        The file: ``.csv``, ``.txt`` or ``.tsv`` (comma, semicolon or tab separated,
        detected from the first lines; decimal point or comma), ``.parquet``, or
        ``.mat``.
    options : ReadOptions, optional
        How to read it: columns, units and ranges, time column and sample time,
        format details, gaps and resampling, the time span to keep. By default
        ``ReadOptions()``.
    require_output : bool
        If False, a file without the output column gives a record with ``y=None``.
    **changes
        Fields of :class:`ReadOptions` to change, by name (``input_col="CV"``,
        ``dt=1.0``); an unknown name is a TypeError.

    Returns
    -------
    Dataset
        With :attr:`Dataset.report` saying what was found and done.

    Raises
    ------
    DataError
        With the file name and the column, line or option that is wrong.
    ParameterError
        An option outside what it accepts.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "r.csv"
    >>> _ = f.write_text("t_s,CV %,X %\\n0,50,40\\n1,60,45\\n2,60,50\\n")
    >>> ds = read_dataset(f, input_col="CV %", output_col="X %", time_col="t_s")
    >>> ds.dt, ds.u.tolist(), ds.y.tolist()
    (1.0, [0.5, 0.6, 0.6], [0.4, 0.45, 0.5])
    """
    opts = read_options(options, **changes)
    table = read_raw_table(
        path,
        delimiter=opts.delimiter,
        decimal=opts.decimal,
        mat_var=opts.mat_var,
        mat_channels=opts.mat_channels,
    )
    if table.n_rows == 0:
        what = "a header but no data rows" if table.file_format != "mat" else "no samples"
        raise DataError(f"{table.source}: the file has {what}")
    if table.file_format in FORMAT_DEFAULTS:  # a loop export names its own columns (_loop)
        opts = FORMAT_DEFAULTS[table.file_format](table, opts)
    in_pos = find_column(table, opts.input_col, "input_col")
    ds = None
    if opts.layout == "long" or (opts.layout == "auto" and in_pos is None and table.has_header):
        cols = long_columns(table, opts, explicit=opts.layout == "long")
        if cols is not None:
            ds = read_long(table, cols, opts, require_output)
    if ds is None:
        ds = read_wide(table, in_pos, opts, require_output)
    if opts.start is None and opts.end is None:
        return ds
    return ds.between(opts.start, opts.end)


def write_table(df: pd.DataFrame, path: str | os.PathLike[str], *, overwrite: bool = True) -> None:
    """Write a CSV or Parquet file atomically (a temporary file, then a rename).

    With ``overwrite=False`` an existing file is never replaced.

    Raises
    ------
    DataError
        An unsupported suffix, an existing file (with ``overwrite=False``) or folder.
    OutputError
        The operating system refused the write (see :func:`valvewatch._atomic.atomic_path`).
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
    import pandas as pd

    assert ds.time_s is not None
    cols: dict[str, NDArray[np.float64]] = {DEFAULT_TIME: ds.time_s, ds.input_name: ds.input_eng}
    if ds.y is not None:
        cols[ds.output_name] = ds.output_eng
    write_table(pd.DataFrame(cols), path, overwrite=overwrite)
