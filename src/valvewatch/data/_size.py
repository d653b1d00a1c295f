"""The size of a table, estimated before it is parsed, against the memory limits.

A table is parsed whole, so a file far longer than a record may be, or one whose tail holds
no line breaks (a sparse or preallocated file padded with zero bytes, a truncated copy),
would be read to its end and exhaust memory before the sample count could be checked.
:func:`check_text_size` samples a few blocks of the file (its head, middle and end), counts
their line breaks and refuses, in one line naming the file, a file whose estimated rows
exceed :data:`valvewatch._limits.MAX_SAMPLES` or that has a stretch without a line break
longer than :data:`valvewatch._limits.MAX_LINE_BYTES`. :func:`check_parquet_size` reads the
row count from a Parquet file's footer.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import BinaryIO

from .. import _limits
from .._errors import DataError

__all__ = ["ESTIMATE_MARGIN", "check_parquet_size", "check_text_size", "estimate_rows"]

#: Bytes of each block sampled in the middle and at the end of a text file.
BLOCK_BYTES = 65536
#: The estimate refuses only beyond this factor of the limit: rows vary in length (the
#: numbers grow longer down a file), so a file near the limit is parsed and counted exactly.
ESTIMATE_MARGIN = 1.1


def _breaks(block: bytes) -> int:
    n = block.count(b"\n")
    return n if n else block.count(b"\r")  # old Mac line ends


def _no_break_from(fh: BinaryIO, offset: int) -> bool:
    """Whether more than ``MAX_LINE_BYTES`` bytes from ``offset`` hold no line break."""
    fh.seek(offset)
    left = _limits.MAX_LINE_BYTES + 1
    while left > 0:
        chunk = fh.read(min(1 << 20, left))
        if not chunk or b"\n" in chunk or b"\r" in chunk:
            return False  # a line break, or the end of the file ends the line
        left -= len(chunk)
    return True


def estimate_rows(path: Path, head: bytes) -> tuple[int, float, int]:
    """Estimated line count of a text file from its head and two sampled blocks.

    Returns
    -------
    rows : int
        File size times the line breaks per byte over the sampled blocks.
    bytes_per_row : float
        The sampled bytes per line break (inf when none was seen).
    offset : int
        Start of a sampled block (middle or end) that holds no line break, else -1.
    """
    size = os.stat(path).st_size
    if size <= len(head) + 4 * BLOCK_BYTES:  # a small file: count its lines exactly
        with open(path, "rb") as fh:
            data = fh.read()
        breaks = _breaks(data)
        rows = breaks + (0 if data.endswith((b"\n", b"\r")) else 1)
        return rows, size / max(rows, 1), -1
    sampled, breaks, empty_at = len(head), _breaks(head), -1
    with open(path, "rb") as fh:  # two blocks that overlap neither the head nor each other
        for off in (size // 2, size - BLOCK_BYTES):
            fh.seek(off)
            block = fh.read(BLOCK_BYTES)
            n = _breaks(block)
            if n == 0 and empty_at < 0:
                empty_at = off
            sampled, breaks = sampled + len(block), breaks + n
    per_row = sampled / breaks if breaks else float("inf")
    return int(size / per_row), per_row, empty_at


def check_text_size(path: Path, name: str, head: bytes, header_lines: int) -> None:
    """Refuse, before parsing, a text table too long for a record or padded without lines.

    Parameters
    ----------
    path, name : Path, str
        The file and its name in messages.
    head : bytes
        The file's first bytes (as sniffed).
    header_lines : int
        Lines before the first data row.

    Raises
    ------
    DataError
        A stretch of more than ``MAX_LINE_BYTES`` without a line break, or an estimated
        row count above ``ESTIMATE_MARGIN * MAX_SAMPLES``.
    """
    size = os.stat(path).st_size
    rows, per_row, empty_at = estimate_rows(path, head)
    if empty_at >= 0:
        with open(path, "rb") as fh:
            if _no_break_from(fh, empty_at):
                fh.seek(empty_at)
                zeros = not fh.read(BLOCK_BYTES).strip(b"\0")
                what = "only zero bytes" if zeros else "no line break"
                hint = " (a sparse, preallocated or truncated file?)" if zeros else ""
                raise DataError(
                    f"{name}: from byte {empty_at:,} of {size:,} it holds {what} for more than "
                    f"{_limits.MAX_LINE_BYTES:,} bytes, the most a line of a data file may hold "
                    f"(valvewatch._limits.MAX_LINE_BYTES){hint}"
                )
    rows = max(rows - header_lines, 0)
    limit = _limits.MAX_SAMPLES
    if rows > ESTIMATE_MARGIN * limit:
        raise DataError(
            f"{name}: {size:,} bytes at about {per_row:.1f} bytes per row are about {rows:,} "
            f"rows, more than the {limit:,} samples a record may hold in memory "
            "(valvewatch._limits.MAX_SAMPLES, no option raises it); split the file into "
            f"parts of at most {limit:,} rows"
        )


def check_parquet_size(path: Path, name: str) -> None:
    """Refuse, before reading, a Parquet file of more rows than a record may hold.

    The row count is the footer's; a file whose footer cannot be read is left to the
    reader, which names the problem.
    """
    try:
        import pyarrow.parquet as pq

        rows = int(pq.ParquetFile(path).metadata.num_rows)
    except Exception:  # not a Parquet file: the reader says so
        return
    limit = _limits.MAX_SAMPLES
    if rows > limit:
        raise DataError(
            f"{name}: the Parquet file holds {rows:,} rows, more than the {limit:,} samples a "
            "record may hold in memory (valvewatch._limits.MAX_SAMPLES, no option raises it); "
            f"split it into parts of at most {limit:,} rows"
        )
