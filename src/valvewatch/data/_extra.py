"""Extra measured inputs of a record: further columns that a multi-input model takes.

A plant often measures more than the valve's demand: the supply pressure, the
pressures before and after the valve. :func:`extra_input_signals` finds such
columns among the record's other columns (:attr:`Dataset.extra`), checks them as
the reader checks the input (present, numeric, no missing values, inside a given
range up to :data:`RANGE_TOLERANCE`), and maps each to 0..1 of its range: the
given one, or the record's own minimum and maximum (for training).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._build import RANGE_TOLERANCE
from ._columns import matching_columns, unit_of
from ._dataset import Dataset

__all__ = ["ExtraSignals", "extra_input_signals"]

Column = str | int


@dataclass(frozen=True, eq=False)
class ExtraSignals:
    """Extra measured inputs of a record, normalised.

    Attributes
    ----------
    values : ndarray of shape (n_samples, k)
        Each extra input mapped to 0..1 of its range, aligned with the record's samples.
    columns : tuple of str or int
        The columns asked for.
    names : tuple of str
        The columns found.
    units : tuple of str
        Their units, from the column names (empty when a name carries none).
    ranges : tuple of (float, float)
        Engineering values mapped to 0 and 1.
    given : tuple of bool
        Whether each range was given (else it is the record's own minimum and maximum).
    outside : tuple of int
        Samples beyond each range by more than the tolerance (only where a range not
        given is applied to a new record; a given range refuses them).
    """

    values: NDArray[np.float64]
    columns: tuple[Column, ...]
    names: tuple[str, ...]
    units: tuple[str, ...]
    ranges: tuple[tuple[float, float], ...]
    given: tuple[bool, ...]
    outside: tuple[int, ...]


def _find(ds: Dataset, spec: Column, option: str) -> str:
    """The name of the record's column ``spec`` (rules of the reader's column search)."""
    names = list(ds.extra)
    src = ds.source or "record"
    if isinstance(spec, str) and not spec.strip():
        raise DataError(f"{option}: the column name is empty", params=(option,))
    if isinstance(spec, int) or (spec.strip().isdigit() and spec not in names):
        pos = int(spec)
        if not 0 <= pos < len(names):
            raise DataError(
                f"{src}: {option} {pos}: the record has {len(names)} columns "
                f"(positions 0..{len(names) - 1})",
                params=(option,),
            )
        return names[pos]
    hits = [names[i] for i in matching_columns(names, spec)]
    if len(hits) == 1:
        return hits[0]
    if len(hits) > 1:
        raise DataError(
            f"{src}: {option} '{spec}' matches {len(hits)} columns "
            f"({', '.join(repr(n) for n in hits[:6])}); give the full name",
            params=(option,),
        )
    have = ", ".join(repr(n) for n in names[:12]) + (" ..." if len(names) > 12 else "")
    raise DataError(
        f"{src}: no column '{spec}' for {option} (columns are {have})", params=(option,)
    )


def _numbers(ds: Dataset, name: str, option: str) -> NDArray[np.float64]:
    src = ds.source or "record"
    raw = np.asarray(ds.extra[name])
    try:
        v = raw.astype(np.float64)
    except (TypeError, ValueError):
        raise DataError(
            f"{src}: column '{name}' for {option} is not numeric", params=(option,)
        ) from None
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        k = int(bad[0])
        t = float(np.asarray(ds.time_s)[k])
        raise DataError(
            f"{src}: column '{name}' for {option} has {bad.size} missing or non-finite values "
            f"(first at sample {k}, t = {t:g} s); an extra input must be measured at every "
            "sample",
            params=(option,),
        )
    return v


def extra_input_signals(
    ds: Dataset,
    columns: Sequence[Column],
    ranges: Sequence[tuple[float, float] | None] | None = None,
    *,
    given: Sequence[bool] | None = None,
    option: str = "extra_input_col",
    range_option: str = "extra_input_range",
) -> ExtraSignals:
    """The extra inputs ``columns`` of ``ds``, checked and normalised.

    Parameters
    ----------
    ds : Dataset
        The record; its :attr:`~Dataset.extra` columns are searched (by name, ignoring
        case or a bracketed unit, or by 0-based position).
    columns : sequence of str or int
        The extra input columns, in the model's order.
    ranges : sequence of (float, float) or None, optional
        The engineering values that map to 0 and 1, per column; None (or no sequence):
        the record's own minimum and maximum (for a training record).
    given : sequence of bool, optional
        Whether each range in ``ranges`` is strict: values beyond it by more than
        :data:`RANGE_TOLERANCE` of its span are an error. Default: every range passed
        is strict. A range not strict (the training record's own span, applied to a new
        record) only counts such values in ``outside``.
    option, range_option : str
        The option names the messages give.

    Returns
    -------
    ExtraSignals

    Raises
    ------
    DataError
        A column that is missing, matches several, is the record's input or output, is
        not numeric, has missing values, is constant (with no range given), or is beyond
        its given range; each naming the file and the column.
    """
    src = ds.source or "record"
    rng_list = list(ranges) if ranges is not None else [None] * len(columns)
    if len(rng_list) != len(columns):
        raise DataError(
            f"{range_option}: {len(rng_list)} ranges for {len(columns)} extra input columns",
            params=(range_option,),
        )
    strict = list(given) if given is not None else [r is not None for r in rng_list]
    found = [_find(ds, c, option) for c in columns]
    for c, n in zip(columns, found, strict=True):
        if n in (ds.input_name, ds.output_name):
            what = "input" if n == ds.input_name else "output (the position the model predicts)"
            raise DataError(
                f"{src}: {option} '{c}' is the record's {what} column '{n}'", params=(option,)
            )
        if found.count(n) > 1:
            raise DataError(f"{src}: {option} names column '{n}' twice", params=(option,))
    cols, out_ranges, outside = [], [], []
    for n, r, hard in zip(found, rng_list, strict, strict=True):
        v = _numbers(ds, n, option)
        if r is None:
            lo, hi = float(v.min()), float(v.max())
            if not hi > lo:
                raise DataError(
                    f"{src}: column '{n}' for {option} is constant ({lo:g}): it carries "
                    "nothing a model could learn from",
                    params=(option,),
                )
        else:
            lo, hi = float(r[0]), float(r[1])
        a, b = min(lo, hi), max(lo, hi)
        tol = RANGE_TOLERANCE * (b - a)
        beyond = np.flatnonzero((v < a - tol) | (v > b + tol))
        if beyond.size and hard:
            k = int(beyond[0])
            raise DataError(
                f"{src}: column '{n}' for {option} has {beyond.size} values outside "
                f"{lo:g}..{hi:g} beyond its {100 * RANGE_TOLERANCE:g} % tolerance (first at "
                f"sample {k}: {v[k]:g}); use {range_option} to declare its range",
                params=(range_option,),
            )
        cols.append((v - lo) / (hi - lo))
        out_ranges.append((lo, hi))
        outside.append(int(beyond.size))
    values = np.column_stack(cols) if cols else np.empty((ds.n_samples, 0))
    return ExtraSignals(
        values=np.ascontiguousarray(values),
        columns=tuple(columns),
        names=tuple(found),
        units=tuple(unit_of(n) for n in found),
        ranges=tuple(out_ranges),
        given=tuple(bool(g) for g in strict),
        outside=tuple(outside),
    )
