"""Sample stores for the dashboard's tests, written through the store's own API."""

from __future__ import annotations

import pytest

from valvewatch.web import build_sample_store

#: End of the sample stores' last window: 2026-12-15T12:00:00Z.
END = 1_797_336_000.0


@pytest.fixture
def store(tmp_path):
    """12 valves, 60 windows each; V003 has an unacknowledged alarm (Maintenance required)."""
    return build_sample_store(tmp_path / "store", valves=12, windows=60, end=END, rng=0)
