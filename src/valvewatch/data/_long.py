"""Reading a long table (rows of tag, time, value, and perhaps quality) into a :class:`Dataset`."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._build import Found, build, find_time, mapping, median_step, on_grid, range_check
from ._build import signal as read_signal
from ._columns import find_column, missing_column_message
from ._dataset import Dataset, Mapping
from ._options import ReadOptions
from ._table import RawTable
from ._time import ParsedTime, dedupe, parse_time

if TYPE_CHECKING:
    import pandas as pd

_TAG_NAMES = ("tag", "tagname", "tag_name", "name", "point", "pointname", "signal", "item")
_VALUE_NAMES = ("value", "val", "v", "wert")
_QUALITY_NAMES = ("quality", "status", "q")
_GOOD_QUALITY = frozenset({"good", "ok", "g", "valid", "192", "0", "good (192)", ""})

Series = tuple[NDArray[np.float64], NDArray[np.float64]]


def _auto_col(
    table: RawTable, given: str | int | None, names: tuple[str, ...], option: str
) -> int | None:
    if given is not None:
        pos = find_column(table, given, option)
        if pos is None:
            raise DataError(missing_column_message(table, given, option), params=(option,))
        return pos
    for cand in names:
        hits = [i for i, n in enumerate(table.names) if n.strip().lower() == cand]
        if len(hits) == 1:
            return hits[0]
    return None


def long_columns(
    table: RawTable, opts: ReadOptions, *, explicit: bool
) -> tuple[int, int, int | None] | None:
    """Positions of the tag, value and quality columns, or None when it is not a long table."""
    tag = _auto_col(table, opts.tag_col, _TAG_NAMES, "tag_col")
    value = _auto_col(table, opts.value_col, _VALUE_NAMES, "value_col")
    if tag is None or value is None:
        if explicit:
            which = "tag_col" if tag is None else "value_col"
            raise DataError(
                f"{table.source}: a long table needs a tag and a value column; none found for "
                f"{which} (columns are {', '.join(repr(n) for n in table.names[:12])})",
                params=(which,),
            )
        return None
    quality = _auto_col(table, opts.quality_col, _QUALITY_NAMES, "quality_col")
    return tag, value, quality


def _find_tag(tags: pd.Series, spec: str | int, option: str, table: RawTable, tag_col: int) -> str:
    import pandas as pd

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
                f"({', '.join(repr(h) for h in hits[:6])}); give the full tag",
                params=(option,),
            )
    shown = ", ".join(repr(str(n)) for n in unique[:12])
    raise DataError(
        f"{table.source}: no tag '{spec}' for {option} in column {table.label(tag_col)} "
        f"(tags are {shown})",
        params=(option,),
    )


def _tags(
    table: RawTable, tags: pd.Series, tag_pos: int, opts: ReadOptions, require_output: bool
) -> tuple[str, str | None]:
    in_tag = _find_tag(tags, opts.input_col, "input_col", table, tag_pos)
    out_tag = None
    if opts.output_col is not None:
        try:
            out_tag = _find_tag(tags, opts.output_col, "output_col", table, tag_pos)
        except DataError:
            if require_output:
                raise
    if out_tag == in_tag:
        raise DataError(
            f"{table.source}: input_col and output_col both name tag '{in_tag}'",
            params=("input_col", "output_col"),
        )
    return in_tag, out_tag


def _series(
    table: RawTable,
    cols: tuple[int, int, int | None],
    tag: str,
    mask: NDArray[np.bool_],
    m: Mapping,
    opt: str,
    role: str,
    time: tuple[ParsedTime, int],
    opts: ReadOptions,
    found: Found,
) -> Series:
    """Time and value of one tag (bad quality missing, repeats merged); counts into ``found``."""
    _, value_pos, quality_pos = cols
    pt, time_pos = time
    v, n_miss = read_signal(
        table, value_pos, mask, opts.missing_values, found.status, f"{role} tag '{tag}'"
    )
    if quality_pos is not None:
        q = table.frame[quality_pos][mask].astype("string").str.strip().str.lower().fillna("")
        bad_q = ~q.isin(_GOOD_QUALITY).to_numpy(dtype=bool) & ~np.isnan(v)
        if bad_q.any():
            for label, n in (
                table.frame[quality_pos][mask][bad_q].astype("string").value_counts().items()
            ):
                found.status[str(label)] = found.status.get(str(label), 0) + int(n)
            v = np.where(bad_q, np.nan, v)
            n_miss += int(bad_q.sum())
    found.missing[tag] = n_miss
    rows = table.frame.index.to_numpy(dtype=np.int64)[mask]
    range_check(v, m, table, value_pos, rows, opt)
    t = pt.seconds[mask]
    has_t = ~np.isnan(t)
    found.rows_without_time += int(t.size - has_t.sum())
    t, (v,), rows, nd = dedupe(
        t[has_t], [v[has_t]], rows[has_t], policy=opts.duplicates, table=table,
        time_label=f"{table.label(time_pos)} (tag '{tag}')",
    )  # fmt: skip
    found.n_dup += nd
    ok = ~np.isnan(v)
    if not ok.any():
        raise DataError(f"{table.source}: tag '{tag}' has no values with a time stamp")
    return t[ok], v[ok]


def read_long(
    table: RawTable, cols: tuple[int, int, int | None], opts: ReadOptions, require_output: bool
) -> Dataset:
    """The record of a long (tag, time, value) table."""
    name = table.source
    tag_pos, value_pos, _ = cols
    time_pos = find_time(table, opts.time_col)
    if time_pos is None:
        raise DataError(
            f"{name}: a long (tag, time, value) table needs a time column; name it with time_col",
            params=("time_col",),
        )
    tags = table.frame[tag_pos].astype("string").str.strip()
    in_tag, out_tag = _tags(table, tags, tag_pos, opts, require_output)
    pt = parse_time(table, time_pos, time_format=opts.time_format)
    in_map = mapping(opts.input_range, opts.input_unit, in_tag, "kPa")
    out_map = mapping(opts.output_range, opts.output_unit, out_tag or "", "fraction")
    found = Found("long", 0.0, "", 0, {}, {}, 0, pt.start, pt.kind, {}, in_map, out_map,
                  list(table.notes))  # fmt: skip
    series = []
    for tag, m, opt, role in (
        (in_tag, in_map, "input_range", "input"),
        (out_tag, out_map, "output_range", "output"),
    ):
        if tag is not None:
            mask = (tags == tag).fillna(False).to_numpy(dtype=bool)
            series.append(
                _series(table, cols, tag, mask, m, opt, role, (pt, time_pos), opts, found)
            )
    if opts.dt is None:
        found.dt, found.dt_source = median_step(series[0][0], name), "median time step"
    else:
        found.dt, found.dt_source = float(opts.dt), "given"
    t_in = series[0][0]
    same = all(s[0].shape == t_in.shape and np.array_equal(s[0], t_in) for s in series)
    complete = same and sum(found.missing.values()) == 0
    grid = on_grid(t_in, series, complete, found.dt, opts, name)
    found.columns = {"input": in_tag, "tag": table.names[tag_pos],
                     "value": table.names[value_pos], "time": table.names[time_pos]}  # fmt: skip
    if out_tag is not None:
        found.columns["output"] = out_tag
    return build(table, grid, found, opts, (in_tag, out_tag), {})
