"""Arrow columns built from their buffers, so that writing the store never loads pandas.

``pyarrow.array`` asks pandas whether its argument is one of pandas' objects, and so
imports pandas (about 30 MB more resident memory than pyarrow's own) on its first call,
even for a list or a NumPy array. The monitor writes every window through these
builders instead, which make the same arrays (:func:`column` equals ``pa.array(values,
type)`` for the types below) from NumPy buffers; only reading the history as a table
brings pandas in.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa

__all__ = ["column", "list_column"]

_NUMPY: dict[pa.DataType, type[np.generic]] = {
    pa.int8(): np.int8,
    pa.int32(): np.int32,
    pa.int64(): np.int64,
    pa.float32(): np.float32,
    pa.float64(): np.float64,
}


def _bitmap(bits: np.ndarray[Any, np.dtype[np.bool_]]) -> pa.Buffer:
    return pa.py_buffer(np.packbits(bits, bitorder="little"))


def _validity(valid: np.ndarray[Any, np.dtype[np.bool_]]) -> pa.Buffer | None:
    return None if bool(valid.all()) else _bitmap(valid)


def column(values: Sequence[Any] | np.ndarray[Any, Any], type: pa.DataType) -> pa.Array:
    """The Arrow array of ``values`` (None: null) of ``type``: a string, a boolean (no
    nulls), a timestamp (int64 ticks, no nulls), or one of int8, int32, int64, float32,
    float64 (None is null, NaN stays a value)."""
    n = len(values)
    if pa.types.is_string(type):
        enc = [None if v is None else str(v).encode("utf-8") for v in values]
        valid = np.fromiter((e is not None for e in enc), dtype=bool, count=n)
        offsets = np.zeros(n + 1, dtype=np.int32)
        np.cumsum([0 if e is None else len(e) for e in enc], out=offsets[1:])
        data = pa.py_buffer(b"".join(e for e in enc if e))
        bufs = [_validity(valid), pa.py_buffer(offsets), data]
        return pa.Array.from_buffers(type, n, bufs, null_count=n - int(valid.sum()))
    if pa.types.is_boolean(type):
        return pa.Array.from_buffers(type, n, [None, _bitmap(np.asarray(values, dtype=bool))])
    if pa.types.is_timestamp(type):
        ticks = np.ascontiguousarray(values, dtype=np.int64)
        return pa.Array.from_buffers(type, n, [None, pa.py_buffer(ticks)])
    dtype = _NUMPY[type]
    if isinstance(values, np.ndarray):
        valid = np.ones(n, dtype=bool)
        data = np.ascontiguousarray(values, dtype=dtype)
    else:
        valid = np.fromiter((v is not None for v in values), dtype=bool, count=n)
        data = np.array([0 if v is None else v for v in values], dtype=dtype)
    bufs = [_validity(valid), pa.py_buffer(data)]
    return pa.Array.from_buffers(type, n, bufs, null_count=n - int(valid.sum()))


def list_column(arrays: Sequence[np.ndarray[Any, Any]], value_type: pa.DataType) -> pa.Array:
    """The Arrow list array whose rows are ``arrays`` (each one-dimensional)."""
    flat = np.concatenate([np.asarray(a, dtype=_NUMPY[value_type]) for a in arrays])
    offsets = np.r_[0, np.cumsum([len(a) for a in arrays])].astype(np.int32)
    return pa.ListArray.from_arrays(column(offsets, pa.int32()), column(flat, value_type))
