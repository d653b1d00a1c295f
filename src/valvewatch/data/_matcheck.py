"""A structural check of MATLAB v5/v7 files before :func:`scipy.io.loadmat` sees them.

``loadmat`` can crash the interpreter (a segmentation fault, not an exception) on a
damaged file, for example when an array's data tag does not match its dimensions.
This module walks the file's data elements, checks that every size is consistent
and inside the file, and returns the names of the numeric matrices that are safe
to load; ``loadmat`` is then asked for those variables only.
"""

from __future__ import annotations

import struct
import zlib

from .._errors import DataError

__all__ = ["safe_numeric_variables"]

# miTYPE -> item size in bytes (numeric storage types of the MAT v5 format)
_MI_SIZES = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8}
_MI_MATRIX = 14
_MI_COMPRESSED = 15
# mxCLASS: 6 double, 7 single, 8..15 integers
_NUMERIC_CLASSES = set(range(6, 16))
_MAX_INFLATE = 1 << 30  # 1 GiB of decompressed data at most


class _Bad(Exception):
    pass


def _tag(buf: bytes, pos: int, end: int, fmt: str) -> tuple[int, int, int]:
    """(type, byte count, data start) of the element tag at ``pos``."""
    if pos + 8 > end:
        raise _Bad("cut short")
    first, second = struct.unpack(fmt + "II", buf[pos : pos + 8])
    if first >> 16:  # small data element: size in the upper half, data in the tag
        n = first >> 16
        if n > 4:
            raise _Bad("bad small element")
        return first & 0xFFFF, n, pos + 4
    if pos + 8 + second > end:
        raise _Bad("an element runs past the end")
    return first, second, pos + 8


def _next(pos: int, start: int, n: int) -> int:
    if start == pos + 4:  # small element: 8 bytes in all
        return pos + 8
    return start + ((n + 7) // 8) * 8


def _matrix(buf: bytes, pos: int, end: int, fmt: str) -> tuple[str, bool]:
    """(name, is a safe numeric matrix) of the miMATRIX body ``buf[pos:end]``."""
    t, n, s = _tag(buf, pos, end, fmt)
    if t != 6 or n != 8:
        raise _Bad("bad array flags")
    flags = struct.unpack(fmt + "I", buf[s : s + 4])[0]
    cls = flags & 0xFF
    complex_ = bool(flags & 0x0800)
    pos = _next(pos, s, n)
    t, n, s = _tag(buf, pos, end, fmt)
    if t != 5 or n % 4 or n < 8:
        raise _Bad("bad dimensions")
    dims = struct.unpack(fmt + f"{n // 4}i", buf[s : s + n])
    if any(d < 0 for d in dims):
        raise _Bad("negative dimension")
    pos = _next(pos, s, n)
    t, n, s = _tag(buf, pos, end, fmt)
    if t != 1:
        raise _Bad("bad array name")
    try:
        name = buf[s : s + n].decode("ascii")
    except UnicodeDecodeError:
        raise _Bad("bad array name") from None
    if not name.isidentifier():
        raise _Bad("bad array name")
    pos = _next(pos, s, n)
    if cls not in _NUMERIC_CLASSES or complex_:
        return name, False
    count = 1
    for d in dims:
        count *= d
    t, n, s = _tag(buf, pos, end, fmt)
    if t not in _MI_SIZES or n != count * _MI_SIZES[t]:
        raise _Bad(f"the data of '{name}' does not match its dimensions")
    pos = _next(pos, s, n)
    if pos > end:
        raise _Bad("cut short")
    return name, len(dims) == 2


def safe_numeric_variables(buf: bytes, name: str) -> tuple[list[str], list[str]]:
    """Names of all variables, and of the real numeric matrices, of a MAT v5/v7 file.

    Raises
    ------
    DataError
        The file is not a MATLAB v5/v7 file, is a v7.3 (HDF5) file, or is damaged.
    """
    if len(buf) < 128:
        raise DataError(f"{name}: cannot be read as a MATLAB file (shorter than its header)")
    indicator = buf[126:128]
    if indicator == b"IM":
        fmt = "<"
    elif indicator == b"MI":
        fmt = ">"
    else:
        raise DataError(
            f"{name}: cannot be read as a MATLAB file (no MATLAB 5 header; v4 files are not "
            "supported)"
        )
    version = struct.unpack(fmt + "H", buf[124:126])[0]
    if version == 0x0200:
        raise DataError(
            f"{name}: is a MATLAB v7.3 (HDF5) file, which cannot be read; save it with "
            "save(..., '-v7') or export CSV"
        )
    if version != 0x0100:
        raise DataError(f"{name}: cannot be read as a MATLAB file (unknown version {version:#x})")
    out: list[str] = []
    names: list[str] = []
    pos = 128
    end = len(buf)
    try:
        while pos < end:
            if end - pos < 8:
                break  # padding
            t, n, s = _tag(buf, pos, end, fmt)
            if t == _MI_MATRIX:
                if n:
                    var, ok = _matrix(buf, s, s + n, fmt)
                    names.append(var)
                    if ok:
                        out.append(var)
            elif t == _MI_COMPRESSED:
                d = zlib.decompressobj()
                inner = d.decompress(buf[s : s + n], _MAX_INFLATE)
                if d.unconsumed_tail:
                    raise _Bad("a compressed variable is too large")
                it, inn, iss = _tag(inner, 0, len(inner), fmt)
                if it == _MI_MATRIX and inn:
                    var, ok = _matrix(inner, iss, iss + inn, fmt)
                    names.append(var)
                    if ok:
                        out.append(var)
            else:
                raise _Bad(f"unexpected data element of type {t}")
            pos = s + n if t in (_MI_MATRIX, _MI_COMPRESSED) else _next(pos, s, n)
    except (_Bad, zlib.error, struct.error) as exc:
        raise DataError(f"{name}: cannot be read as a MATLAB file (damaged: {exc})") from None
    return names, out
