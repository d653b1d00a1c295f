"""MATLAB ``.mat`` files (v4 to v7, through :func:`scipy.io.loadmat`)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import DataError
from ._matcheck import safe_numeric_variables
from ._table import RawTable

__all__ = ["read_mat_table"]

CHANNELS = ("auto", "rows", "columns")


def _numeric(v: Any) -> bool:
    return isinstance(v, np.ndarray) and v.dtype.kind in "biuf" and v.ndim <= 2 and v.size > 0


def read_mat_table(
    path: Path, name: str, *, variable: str | None = None, channels: str = "auto"
) -> RawTable:
    """Read a MATLAB file into a :class:`RawTable` of channels.

    Parameters
    ----------
    path : Path
        The ``.mat`` file.
    name : str
        The file, for messages.
    variable : str, optional
        The matrix to read. By default the only numeric matrix in the file; or, when
        the file holds only vectors of one length, each vector is a channel named
        after its variable.
    channels : {"auto", "rows", "columns"}
        Whether each row or each column of the matrix is one channel; ``"auto"``
        takes the shorter side as the channels (the DAMADICS file is (11, 3600):
        11 channels in rows). Channels of a matrix are named ``"0"``, ``"1"``, ...

    Raises
    ------
    DataError
        Not a MATLAB file, a v7.3 (HDF5) file, no such variable, no numeric matrix.
    """
    if channels not in CHANNELS:
        raise DataError(f"mat_channels: expected one of {', '.join(CHANNELS)}; got {channels!r}")

    try:
        buf = path.read_bytes()
    except OSError as exc:
        raise DataError(f"{name}: cannot be read ({exc.strerror or exc})") from None
    all_names, numeric_names = safe_numeric_variables(buf, name)
    if variable is not None and variable in all_names and variable not in numeric_names:
        raise DataError(
            f"{name}: variable '{variable}' is not a real numeric matrix (a struct, cell, text "
            "or complex array); choose a numeric matrix with mat_var"
        )
    if variable is not None and variable not in all_names:
        shown = ", ".join(repr(v) for v in all_names[:12]) or "none"
        raise DataError(f"{name}: no variable '{variable}' in the MATLAB file (it has {shown})")
    if not numeric_names:
        shown = ", ".join(repr(v) for v in all_names[:12]) or "none"
        raise DataError(f"{name}: the MATLAB file holds no numeric matrix (variables: {shown})")
    return _load(buf, name, numeric_names, variable, channels)


def _load(
    buf: bytes, name: str, numeric_names: list[str], variable: str | None, channels: str
) -> RawTable:
    """Load the numeric variables (parsed safely before) and choose the table."""
    import scipy.io

    try:
        contents = scipy.io.loadmat(io.BytesIO(buf), squeeze_me=False, variable_names=numeric_names)
    except NotImplementedError as exc:
        raise DataError(
            f"{name}: is a MATLAB v7.3 (HDF5) file, which cannot be read; save it with "
            "save(..., '-v7') or export CSV"
        ) from exc
    except Exception as exc:  # loadmat parses untrusted bytes and raises many types
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise DataError(f"{name}: cannot be read as a MATLAB file ({first[:160]})") from exc
    return _choose(contents, name, variable, channels)


def _choose(contents: dict[str, Any], name: str, variable: str | None, channels: str) -> RawTable:
    """The named variable's matrix, else the only matrix, else vectors of one length."""
    import pandas as pd

    variables = {k: v for k, v in contents.items() if not k.startswith("__")}
    if not variables:
        raise DataError(f"{name}: the MATLAB file holds no variables")
    listing = ", ".join(f"'{k}' {getattr(v, 'shape', '')}" for k, v in list(variables.items())[:12])
    if variable is not None:
        if variable not in variables:
            raise DataError(
                f"{name}: no variable '{variable}' in the MATLAB file (it has {listing})"
            )
        v = variables[variable]
        if not _numeric(v):
            kind = getattr(getattr(v, "dtype", None), "kind", "")
            what = "a struct or cell array" if kind in "OV" else "not a numeric matrix"
            raise DataError(
                f"{name}: variable '{variable}' is {what} (shape {getattr(v, 'shape', '?')}); "
                "choose a numeric matrix with mat_var"
            )
        return _matrix_table(np.asarray(v), name, variable, channels)
    numeric = {k: np.asarray(v) for k, v in variables.items() if _numeric(v)}
    matrices = {k: v for k, v in numeric.items() if min(v.shape) > 1}
    if len(matrices) == 1:
        k, v = next(iter(matrices.items()))
        return _matrix_table(v, name, k, channels)
    if len(matrices) > 1:
        raise DataError(
            f"{name}: the MATLAB file holds several matrices ({listing}); choose one with mat_var"
        )
    vectors = {k: v.reshape(-1) for k, v in numeric.items() if v.size > 1}
    lengths = {v.size for v in vectors.values()}
    if not vectors:
        raise DataError(f"{name}: the MATLAB file holds no numeric matrix or vector ({listing})")
    if len(lengths) > 1:
        raise DataError(
            f"{name}: the MATLAB file's vectors have different lengths ({listing}); "
            "choose a matrix with mat_var"
        )
    frame = pd.DataFrame({i: v.astype(np.float64) for i, v in enumerate(vectors.values())})
    return RawTable(frame=frame, names=tuple(vectors), source=name, file_format="mat")


def _matrix_table(v: np.ndarray, name: str, var: str, channels: str) -> RawTable:
    import pandas as pd

    if v.ndim == 1:
        v = v.reshape(-1, 1)
    rows = channels == "rows" or (channels == "auto" and v.shape[0] < v.shape[1])
    m = v.T if rows else v
    frame = pd.DataFrame(np.ascontiguousarray(m, dtype=np.float64))
    table = RawTable(
        frame=frame,
        names=tuple(str(i) for i in range(m.shape[1])),
        source=name,
        file_format="mat",
        has_header=False,
    )
    table.notes.append(
        f"variable '{var}' {v.shape}: {m.shape[1]} channels in {'rows' if rows else 'columns'}, "
        f"{m.shape[0]} samples"
    )
    return table
