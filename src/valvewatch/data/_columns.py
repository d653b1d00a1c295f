"""Choosing columns by name or position, and reading units from header names."""

from __future__ import annotations

import re
from collections.abc import Sequence

from .._errors import DataError
from ._table import RawTable

__all__ = [
    "UNIT_RANGES",
    "base_name",
    "find_column",
    "matching_columns",
    "normalise_unit",
    "unit_of",
]

#: Default range (the values that mean 0 and 1) of each unit: the standard pneumatic
#: signal 20..100 kPa (0.2..1.0 bar, 3..15 psi), the 4..20 mA current loop, percent and
#: fraction of stroke.
UNIT_RANGES: dict[str, tuple[float, float]] = {
    "kPa": (20.0, 100.0),
    "bar": (0.2, 1.0),
    "psi": (3.0, 15.0),
    "mA": (4.0, 20.0),
    "%": (0.0, 100.0),
    "fraction": (0.0, 1.0),
}
_UNIT_WORDS = {
    "kpa": "kPa",
    "bar": "bar",
    "psi": "psi",
    "ma": "mA",
    "%": "%",
    "pct": "%",
    "percent": "%",
    "fraction": "fraction",
    "frac": "fraction",
    "1": "fraction",
    "-": "fraction",
}
_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")
_SUFFIX = re.compile(r"^(.*?)(?:[\s_.\-]+(kpa|bar|psi|ma|pct|percent)|\s*(%))$", re.IGNORECASE)


def normalise_unit(text: str) -> str:
    """``"KPA"`` -> ``"kPa"``, ``"pct"`` -> ``"%"``; unknown units are returned stripped."""
    t = text.strip()
    return _UNIT_WORDS.get(t.lower(), t)


def unit_of(name: str) -> str:
    """The unit in a header name: ``"CV [%]"``, ``"P (kPa)"``, ``"LC74_20CV_pct"``, ``"I_mA"``.

    Returns ``""`` when the name carries no unit.
    """
    m = _BRACKET.match(name)
    if m and m.group(2):
        return normalise_unit(m.group(2))
    m = _SUFFIX.match(name)
    if m and m.group(1):
        return normalise_unit(m.group(2) or m.group(3))
    return ""


def base_name(name: str) -> str:
    """The name without a bracketed unit: ``"CV [%]"`` -> ``"CV"``."""
    m = _BRACKET.match(name)
    return (m.group(1) if m and m.group(1) else name).strip()


def matching_columns(names: Sequence[str], spec: str) -> list[int]:
    """Positions of the columns of ``names`` that the name ``spec`` matches, by the first
    rule that matches any: exactly; ignoring case and blanks; without its bracketed unit;
    as the last part of a historian tag. Empty when none matches."""
    want = spec.strip()
    rules = (
        lambda n: n == spec,
        lambda n: n.strip().lower() == want.lower(),
        lambda n: base_name(n).lower() == base_name(want).lower(),
        lambda n: re.split(r"[.:/]", n.strip())[-1].lower() == want.lower(),
    )
    for rule in rules:
        hits = [i for i, n in enumerate(names) if rule(n)]
        if hits:
            return hits
    return []


def find_column(table: RawTable, spec: str | int, option: str) -> int | None:
    """Position of the column ``spec`` names, or None if there is no such column.

    A name matches, in this order: exactly; ignoring case and blanks; without its
    bracketed unit (``CV`` finds ``CV [%]``); as the last part of a historian tag
    (``PV`` finds ``FIC101.PV``). A whole number that is not a column name is the
    0-based column position.

    Raises
    ------
    DataError
        The name matches several columns, or a position is outside the table.
    """
    names = table.names
    if isinstance(spec, str) and not spec.strip():
        raise DataError(f"{option}: the column name is empty")
    if isinstance(spec, int) or (spec.strip().isdigit() and spec not in names):
        pos = int(spec)
        if not 0 <= pos < len(names):
            raise DataError(
                f"{table.source}: {option} {pos}: the file has {len(names)} columns "
                f"(positions 0..{len(names) - 1})"
            )
        return pos
    hits = matching_columns(names, spec)
    if len(hits) == 1:
        return hits[0]
    if len(hits) > 1:
        same = len({names[i] for i in hits}) == 1
        where = ", ".join(str(i) for i in hits)
        if same:
            raise DataError(
                f"{table.source}: column '{names[hits[0]]}' appears {len(hits)} times in "
                f"the header (positions {where}); rename one or choose it by position "
                f"with {option}=N"
            )
        raise DataError(
            f"{table.source}: {option} '{spec}' matches {len(hits)} columns "
            f"({', '.join(repr(names[i]) for i in hits[:6])}); give the full name"
        )
    return None


def missing_column_message(table: RawTable, spec: str | int, option: str) -> str:
    """The message for a column that is not in the file, with a hint at the likely cause."""
    have = ", ".join(repr(n) for n in table.names[:12])
    if len(table.names) > 12:
        have += f", ... ({len(table.names)} in all)"
    msg = f"{table.source}: no column '{spec}' for {option} (columns are {have})"
    if len(table.names) == 1 and table.file_format == "csv":
        msg += (
            "; the header has a single field: is the file separated by something other "
            "than comma, semicolon or tab? (use delimiter=...)"
        )
    elif not table.has_header and table.file_format == "csv":
        msg += "; the first line looks like data, not a header: choose columns by position"
    elif table.file_format == "mat":
        msg += "; choose MATLAB channels by position, e.g. input_col=5"
    return msg
