"""Tag metadata of the valves: what the plant calls each one (no web framework here).

The dashboard shows a valve's ``description`` ("Feed pump recycle valve"), ``service``
("boiler feed water"), ``area`` ("Unit 2") and ``unit`` (the position's engineering unit,
"%") on its tile and its page, when the data source has them. They come as a plain mapping
``valve -> {key: text}`` (:func:`check_tags`), passed to :func:`~._app.create_app` or
:func:`~._server.serve` (:func:`~._monitor_web.run_dashboard` takes each valve's from its
:class:`~valvewatch.live.ValveConfig`), or read from a file by :func:`read_tags`:

- a monitor configuration (``.toml``): each ``[[valve]]`` table's ``name`` and its optional
  keys of :data:`TAG_KEYS`;
- a fleet manifest (``.csv``): the ``valve`` column and the optional columns of
  :data:`TAG_KEYS`.

A valve without any of them has no entry.
"""

from __future__ import annotations

import csv
import io
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._errors import ParameterError

__all__ = ["MAX_TAG_CHARS", "TAG_KEYS", "check_tags", "position_ranges", "read_tags"]

#: The keys of a valve's tag metadata, in the order the pages show them.
TAG_KEYS = ("description", "service", "area", "unit")
#: The longest text a tag key may hold.
MAX_TAG_CHARS = 200
#: The largest tags file read, bytes.
_MAX_BYTES = 8 << 20


def _entry(where: str, d: Mapping[str, Any]) -> dict[str, str]:
    out: dict[str, str] = {}
    for k in TAG_KEYS:
        v = d.get(k)
        if v is None or v == "":
            continue
        if not isinstance(v, str) or len(v) > MAX_TAG_CHARS or "\n" in v:
            raise ParameterError(
                f"{where}: {k!r} must be one line of text of at most {MAX_TAG_CHARS} "
                f"characters, got {str(v)[:40]!r}"
            )
        out[k] = v.strip()
    return out


def check_tags(
    tags: Mapping[str, Mapping[str, Any]] | None, source: str = "tags"
) -> dict[str, dict[str, str]]:
    """The tag mapping ``valve -> {description, service, area, unit}``, checked.

    Unknown keys of an entry are ignored (a configuration's valve table has many); each
    value must be a line of text. Raises a :class:`ParameterError` naming ``source``, the
    valve and the key.

    >>> check_tags({"V001": {"description": "Feed valve", "unit": "%", "model": "v.json"}})
    {'V001': {'description': 'Feed valve', 'unit': '%'}}
    """
    from ..live import check_valve_name

    out: dict[str, dict[str, str]] = {}
    for valve, d in (tags or {}).items():
        try:
            check_valve_name(valve)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None
        if not isinstance(d, Mapping):
            raise ParameterError(f"{source}: valve {valve!r}: must be a table of tag keys")
        entry = _entry(f"{source}: valve {valve!r}", d)
        if entry:
            out[valve] = entry
    return out


def read_tags(path: str | Path) -> dict[str, dict[str, str]]:
    """The tag metadata in a monitor configuration (``.toml``) or a fleet manifest (``.csv``).

    Raises
    ------
    ParameterError
        One line naming the file (and the table, row or column) of the first problem.
    """
    p = Path(path)
    try:
        with p.open("rb") as f:
            raw = f.read(_MAX_BYTES + 1)
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read the tags ({exc.strerror or exc})") from None
    if len(raw) > _MAX_BYTES:
        raise ParameterError(f"{path}: larger than {_MAX_BYTES >> 20} MiB")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ParameterError(f"{path}: not UTF-8 text") from None
    if p.suffix.lower() == ".toml":
        return _from_config(str(path), text)
    if p.suffix.lower() == ".csv":
        return _from_manifest(str(path), text)
    raise ParameterError(
        f"{path}: tags come from a monitor configuration (.toml) or a fleet manifest (.csv)"
    )


def _valve_tables(name: str, text: str) -> dict[str, dict[str, Any]]:
    """A monitor configuration's ``[[valve]]`` tables by valve name."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{name}: not TOML ({exc})") from None
    tables = doc.get("valve", [])
    if not isinstance(tables, list):
        raise ParameterError(f"{name}: 'valve' must be [[valve]] tables")
    out: dict[str, dict[str, Any]] = {}
    for i, t in enumerate(tables):
        if not isinstance(t, dict) or not isinstance(t.get("name"), str):
            raise ParameterError(f"{name}: [[valve]] {i + 1}: no 'name'")
        out[t["name"]] = t
    return out


def _from_config(name: str, text: str) -> dict[str, dict[str, str]]:
    return check_tags(_valve_tables(name, text), name)


def position_ranges(path: str | Path) -> dict[str, tuple[float, float]]:
    """Each valve's ``position_range`` in a monitor configuration (those that give one).

    The monitor's configuration is checked whole when the monitor starts; here a range
    that is not two different finite numbers is left out (the page then says the stroke
    is assumed to be 0..100).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: cannot read the configuration ({exc})") from None
    out: dict[str, tuple[float, float]] = {}
    for valve, t in _valve_tables(str(path), text).items():
        r = t.get("position_range")
        if isinstance(r, list) and len(r) == 2 and all(isinstance(v, int | float) for v in r):
            lo, hi = float(r[0]), float(r[1])
            if math.isfinite(lo) and math.isfinite(hi) and lo != hi:
                out[valve] = (lo, hi)
    return out


def _from_manifest(name: str, text: str) -> dict[str, dict[str, str]]:
    rows = csv.DictReader(io.StringIO(text, newline=""))
    if rows.fieldnames is None or "valve" not in rows.fieldnames:
        raise ParameterError(f"{name}: a fleet manifest needs a 'valve' column")
    tags: dict[str, dict[str, Any]] = {}
    for i, r in enumerate(rows, start=2):
        valve = (r.get("valve") or "").strip()
        if not valve:
            raise ParameterError(f"{name}: row {i}: column 'valve' is empty")
        if valve in tags:
            raise ParameterError(f"{name}: row {i}: valve {valve!r} listed twice")
        tags[valve] = {k: r.get(k) for k in TAG_KEYS}
    return check_tags(tags, name)
