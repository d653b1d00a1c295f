"""The records a fit learns from: holding out validation, and bounding a long record.

A fit takes its data as lists of contiguous pieces (segments); the functions here cut them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["FIT_BLOCKS", "Pieces", "as_pieces", "bounded_pieces", "split_holdout"]

Pieces = list[NDArray[np.float64]]


def split_holdout(
    u: ArrayLike | Sequence[ArrayLike], y: ArrayLike | Sequence[ArrayLike], fraction: float
) -> tuple[Pieces, Pieces, Pieces, Pieces]:
    """Hold out the last ``fraction`` of the samples (the tail of the last records).

    A piece of ``u`` may be 2-D (n, 1 + n_extra), the input with its extra inputs:
    pieces are cut along their first axis and counted in samples.
    """
    ua = u if isinstance(u, list | tuple) else list(np.atleast_2d(np.asarray(u, dtype=float)))
    ya = y if isinstance(y, list | tuple) else list(np.atleast_2d(np.asarray(y, dtype=float)))
    tu = [np.asarray(a, dtype=np.float64) for a in ua]
    ty = [np.asarray(a, dtype=np.float64) for a in ya]
    want = round(fraction * sum(len(a) for a in tu))
    vu: Pieces = []
    vy: Pieces = []
    while want > 0 and tu:
        a, b = tu.pop(), ty.pop()
        if len(a) <= want or (len(a) - want) < 0.1 * len(a):
            vu.insert(0, a)
            vy.insert(0, b)
            want -= len(a)
        else:
            cut = len(a) - want
            tu.append(a[:cut])
            ty.append(b[:cut])
            vu.insert(0, a[cut:])
            vy.insert(0, b[cut:])
            want = 0
    return tu, ty, vu, vy


#: Blocks the training samples are taken in when a record is longer than the fit takes.
FIT_BLOCKS = 10


def as_pieces(a: ArrayLike | Sequence[ArrayLike]) -> Pieces:
    rows = a if isinstance(a, list | tuple) else list(np.atleast_2d(np.asarray(a, dtype=float)))
    return [np.asarray(x, dtype=np.float64) for x in rows]


def bounded_pieces(
    u: Pieces, y: Pieces, max_samples: int, min_len: int, n_blocks: int = FIT_BLOCKS
) -> tuple[Pieces, Pieces]:
    """At most ``max_samples`` training samples, as ``n_blocks`` evenly spaced whole blocks.

    Records of at most ``max_samples`` samples are returned as they are (the same
    arrays). A longer one gives ``n_blocks`` blocks of ``max_samples // n_blocks``
    consecutive samples, spread evenly from its first sample to its last (so that
    slow changes over the record are all seen); a block that spans two segments
    is cut at the boundary, and pieces shorter than ``min_len`` are dropped. The
    blocks are segments of their own: no recurrence runs across them. Training
    cost then no longer grows with the record.
    """
    sizes = [len(a) for a in u]
    total = int(sum(sizes))
    if total <= max_samples:
        return u, y
    block = max_samples // n_blocks
    starts = np.round(np.linspace(0, total - block, n_blocks)).astype(np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    out_u: Pieces = []
    out_y: Pieces = []
    for s in starts:
        e = s + block
        for j in range(len(u)):
            a, b = max(int(s), int(offsets[j])), min(int(e), int(offsets[j + 1]))
            if b - a >= min_len:
                out_u.append(u[j][a - offsets[j] : b - offsets[j]])
                out_y.append(y[j][a - offsets[j] : b - offsets[j]])
    return out_u, out_y
