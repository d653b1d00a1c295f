"""The store's window verdicts: Parquet parts, one valve and one UTC day each.

``STORE/windows/valve=V001/date=2026-12-15/part-000000000001-000000000040.parquet``
holds consecutive windows of one valve, named after its first and last window number.
A part is written to a temporary file, synced, renamed into place and its folder
synced (:func:`write_parts`), tagged with the store's identity in its Parquet metadata;
readers take only the parts the store's catalogue records and the windows the SQLite
state commits (:func:`read_history`, :mod:`._parts`).
"""

from __future__ import annotations

import datetime as _dt
import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ...ne107 import NE107
from ...pipeline import STORE_COLUMNS, verdicts, window_schema
from ._arrow import column
from ._parts import PLACE_TAG, STORE_TAG, Part, temp_name
from ._records import JournalEntry, WindowRecord

if TYPE_CHECKING:  # pandas only for reading the history: the monitor never loads it
    import pandas as pd

__all__ = [
    "WINDOWS",
    "WINDOW_COLUMNS",
    "WINDOW_SCHEMA",
    "contained_parts",
    "list_parts",
    "listed_parts",
    "raw_parts",
    "read_history",
    "tag_table",
    "valves_on_disk",
    "with_late_diagnoses",
    "write_day_parts",
    "write_parts",
]

#: The folder of the window parts in a store directory.
WINDOWS = "windows"
_PART_RE = re.compile(r"^part-(\d{12})-(\d{12})\.parquet$")

#: Columns of the window tables, in order (``valve`` comes from the partition path):
#: :data:`valvewatch.pipeline.STORE_COLUMNS`, a view of the one window schema.
WINDOW_COLUMNS: tuple[str, ...] = STORE_COLUMNS

_TS = pa.timestamp("us", tz="UTC")

#: The parts' Arrow schema. Columns added later (``verdict``, the diagnosis) are null
#: in the parts of older stores, which are read with this schema.
WINDOW_SCHEMA = window_schema(WINDOW_COLUMNS)


def write_parts(
    root: Path, valve: str, records: list[WindowRecord], sid: str | None = None
) -> list[Path]:
    """Write ``records`` of ``valve`` under ``root`` (the windows folder), a part per day.

    Returns the parts written, each synced and renamed into place, tagged with the
    store's identity ``sid``.
    """
    return write_day_parts(root, valve, records, _records_table, sid)


def write_day_parts(
    root: Path,
    valve: str,
    rows: Sequence[Any],
    table: Callable[[Sequence[Any]], pa.Table],
    sid: str | None = None,
) -> list[Path]:
    """Write ``rows`` (each with ``seq`` and ``end_time``) as day parts of ``valve``.

    The layout of the windows (and of the traces): ``root/valve=V/date=D/part-F-L.parquet``
    named after the first and last window number, each synced and renamed into place,
    its metadata (and its temporary file's name) carrying the store's identity ``sid``.
    """
    by_day: dict[str, list[Any]] = {}
    for r in rows:
        day = _dt.datetime.fromtimestamp(r.end_time, tz=_dt.UTC).date().isoformat()
        by_day.setdefault(day, []).append(r)
    out = []
    for day, recs in by_day.items():
        folder = root / f"valve={valve}" / f"date={day}"
        folder.mkdir(parents=True, exist_ok=True)
        name = f"part-{recs[0].seq:012d}-{recs[-1].seq:012d}.parquet"
        tmp = folder / temp_name(name, sid)
        try:
            _write_table(tag_table(table(recs), sid, (folder / name).relative_to(root)), tmp)
            _publish_part(tmp, folder / name)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        out.append(folder / name)
    return out


def tag_table(table: pa.Table, sid: str | None, place: Path) -> pa.Table:
    """``table`` with the store's identity and the part's ``place`` (its path under the
    windows or traces folder) in its schema's metadata (as it is without an identity)."""
    if sid is None:
        return table
    tags = {STORE_TAG: sid.encode(), PLACE_TAG: place.as_posix().encode()}
    return table.replace_schema_metadata({**(table.schema.metadata or {}), **tags})


def valves_on_disk(root: Path) -> list[str]:
    """The valves that have a folder under ``root`` (the windows folder), sorted."""
    if not root.is_dir():
        return []
    return sorted(p.name[6:] for p in root.glob("valve=*") if p.is_dir())


def list_parts(root: Path, valve: str, committed: int | None = None) -> list[tuple[Path, int, int]]:
    """The part files of ``valve`` on disk: (path, first window number, last), by first
    number (the rules of a store written before the catalogue, :mod:`._parts`).

    A part whose numbers another part holds too (left by an interrupted compaction) is
    not listed; with ``committed``, neither is one that claims a number above it.
    """
    out = []
    for folder in (root / f"valve={valve}").glob("date=*"):
        out += raw_parts(folder)
    if committed is not None:
        out = [p for p in out if p[2] <= committed]
    return _uncontained(sorted(out, key=lambda x: (x[1], -x[2])))


def raw_parts(folder: Path) -> list[tuple[Path, int, int]]:
    """Every part in one valve-day ``folder``: (path, first, last), by first then longest."""
    out = []
    for p in folder.glob("part-*.parquet"):
        m = _PART_RE.match(p.name)
        if m:
            out.append((p, int(m.group(1)), int(m.group(2))))
    return sorted(out, key=lambda x: (x[1], -x[2]))


def _uncontained(parts: list[tuple[Path, int, int]]) -> list[tuple[Path, int, int]]:
    out: list[tuple[Path, int, int]] = []
    top = -1
    for p in parts:
        if p[2] > top:
            out.append(p)
            top = p[2]
    return out


def contained_parts(root: Path, valve: str) -> list[Path]:
    """The parts of ``valve`` that :func:`list_parts` leaves out (a merged part holds them)."""
    listed = {p for p, _, _ in list_parts(root, valve)}
    return [p for f in (root / f"valve={valve}").glob("date=*") for p, _, _ in raw_parts(f)
            if p not in listed]  # fmt: skip


def read_history(
    root: Path,
    valves: Sequence[str],
    committed_seq: Callable[[str], int],
    since: float | None = None,
    until: float | None = None,
    parts: Callable[[str], list[Part]] | None = None,
) -> pd.DataFrame:
    """The committed window verdicts of ``valves`` whose end time is in ``[since, until)``.

    ``committed_seq(valve)`` gives the number of the valve's last committed window;
    windows above it, and repeated numbers, are dropped. ``parts(valve)`` lists the
    valve's parts the store recorded (default: those on disk, for a store written
    before the catalogue). See :meth:`Store.history`.
    """
    import pandas as pd

    since_day = (
        None if since is None else _dt.datetime.fromtimestamp(since, tz=_dt.UTC).date().isoformat()
    )
    frames = []
    for v in valves:
        committed = committed_seq(v)  # read before listing: a part renamed later is newer
        tables = _read_parts(root, v, committed, since_day, parts)
        if not tables:
            continue
        df = pa.concat_tables(tables).to_pandas()
        df = df[df["seq"] <= committed].drop_duplicates("seq").sort_values("seq")
        _fill_verdicts(df)
        df.insert(0, "valve", v)
        frames.append(df)
    if not frames:
        return _empty_history()
    out = pd.concat(frames, ignore_index=True)
    if since is not None:
        out = out[out["end_time"] >= pd.Timestamp(since, unit="s", tz="UTC")]
    if until is not None:
        out = out[out["end_time"] < pd.Timestamp(until, unit="s", tz="UTC")]
    return out.sort_values(["valve", "seq"]).reset_index(drop=True)


def listed_parts(
    root: Path, valve: str, parts: Callable[[str], list[Part]] | None, committed: int
) -> list[tuple[Path, int, int]]:
    """``parts(valve)`` as (path, first, last); without it, :func:`list_parts`."""
    if parts is None:
        return list_parts(root, valve, committed)
    return [(p.path, p.first, p.last) for p in parts(valve)]


def _read_parts(
    root: Path,
    valve: str,
    committed: int,
    since_day: str | None,
    parts: Callable[[str], list[Part]] | None = None,
) -> list[pa.Table]:
    """The committed parts of ``valve`` (from ``since_day``), read.

    A part deleted between listing and reading was merged by a compaction, whose
    merged part was in place before the deletion: the parts are listed again.
    """
    for attempt in range(5):
        try:
            return [
                pq.read_table(p, schema=WINDOW_SCHEMA)
                for p, first, _last in listed_parts(root, valve, parts, committed)
                if first <= committed and (since_day is None or p.parent.name[5:] >= since_day)
            ]
        except FileNotFoundError:
            if attempt == 4:
                raise
    raise AssertionError("unreachable")  # pragma: no cover


def _fill_verdicts(df: pd.DataFrame) -> None:
    """The verdicts of windows stored before the store kept them, from ``faulty``."""
    old = df["verdict"].isna().to_numpy()
    if old.any():
        df.loc[old, "verdict"] = verdicts(df["faulty"].to_numpy()[old])


def _empty_history() -> pd.DataFrame:
    import pandas as pd

    df = WINDOW_SCHEMA.empty_table().to_pandas()
    df.insert(0, "valve", pd.Series([], dtype=object))
    return df


def _times_us(t: Sequence[float]) -> pa.Array:
    return column(np.round(np.asarray(t, dtype=np.float64) * 1e6).astype(np.int64), _TS)


def _records_table(recs: Sequence[WindowRecord]) -> pa.Table:
    return pa.table(
        {
            "seq": column([r.seq for r in recs], pa.int64()),
            "start_time": _times_us([r.start_time for r in recs]),
            "end_time": _times_us([r.end_time for r in recs]),
            "energy_input": column([r.energy_input for r in recs], pa.float64()),
            "energy_output": column([r.energy_output for r in recs], pa.float64()),
            "energy_residual": column([r.energy_residual for r in recs], pa.float64()),
            "score": column([r.score for r in recs], pa.float64()),
            "threshold": column([r.threshold for r in recs], pa.float64()),
            "residual_rms_pct": column([r.residual_rms_pct for r in recs], pa.float64()),
            "faulty": column([r.faulty for r in recs], pa.bool_()),
            "verdict": column([r.verdict_word for r in recs], pa.string()),
            "status": column([NE107(r.status).key for r in recs], pa.string()),
            "status_code": column([int(r.status) for r in recs], pa.int8()),
            "diagnosis_fault": column([r.diagnosis_fault for r in recs], pa.string()),
            "diagnosis_size": column([r.diagnosis_size for r in recs], pa.float64()),
            "diagnosis_unit": column([r.diagnosis_unit for r in recs], pa.string()),
            "diagnosis": column([r.diagnosis for r in recs], pa.string()),
        },
        schema=WINDOW_SCHEMA,
    )


def _write_table(table: pa.Table, tmp: Path) -> None:
    """Write a Parquet file and sync it to disk."""
    pq.write_table(table, tmp)
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _publish_part(tmp: Path, final: Path) -> None:
    """Rename the synced temporary part into place and sync its folder."""
    os.replace(tmp, final)
    fd = os.open(final.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def with_late_diagnoses(h: pd.DataFrame, late: list[tuple[Any, ...]]) -> pd.DataFrame:
    """The windows ``h`` with the diagnoses journaled after they were stored put in."""
    if not late or h.empty:
        return h
    h = h.copy()
    index = dict(zip(zip(h["valve"], h["seq"].astype(int), strict=True), h.index, strict=True))
    for valve, seq, fault, words, ranked in late:
        i = index.get((valve, int(seq)))
        if i is None:
            continue
        top = (JournalEntry.parse_ranked(ranked) or [{}])[0]
        same = top.get("fault") == fault and fault != "unknown"
        h.at[i, "diagnosis_fault"] = fault
        h.at[i, "diagnosis_size"] = top.get("size") if same else None
        h.at[i, "diagnosis_unit"] = top.get("unit") if same else None
        h.at[i, "diagnosis"] = words
    return h
