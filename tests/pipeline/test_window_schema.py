"""The one window schema: every table's columns are fields of WINDOW_TYPES, in its order."""

from __future__ import annotations

import pytest

from valvewatch.pipeline import STORE_COLUMNS, WINDOW_COLUMNS, WINDOW_FIELDS, WINDOW_TYPES


def _arrow_name(name: str) -> str:
    """Arrow's spelling of a WINDOW_TYPES entry."""
    return {"float64": "double", "timestamp[us, UTC]": "timestamp[us, tz=UTC]"}.get(name, name)


def _in_order(columns: tuple[str, ...]) -> bool:
    order = list(WINDOW_TYPES)
    positions = [order.index(c) for c in columns]
    return positions == sorted(positions)


@pytest.mark.parametrize("columns", [WINDOW_COLUMNS, STORE_COLUMNS], ids=["fleet", "store"])
def test_each_table_is_a_view_of_the_schema_in_its_order(columns):
    assert set(columns) <= set(WINDOW_TYPES)
    assert len(set(columns)) == len(columns)
    assert _in_order(columns)


def test_detect_json_keys_are_fields_of_the_schema():
    # the JSON's own key order is its contract (DESIGN.md), so only the names are shared
    assert set(WINDOW_FIELDS) <= set(WINDOW_TYPES)
    assert _in_order(("window", "seq")) and not _in_order(("seq", "window"))


def test_the_store_parts_are_written_with_the_schema_s_types():
    from valvewatch.live.store import WINDOW_COLUMNS as STORE
    from valvewatch.live.store._windows import WINDOW_SCHEMA

    assert STORE == STORE_COLUMNS and WINDOW_SCHEMA.names == list(STORE_COLUMNS)
    assert [(f.name, str(f.type)) for f in WINDOW_SCHEMA] == [
        (c, _arrow_name(WINDOW_TYPES[c])) for c in STORE_COLUMNS
    ]
