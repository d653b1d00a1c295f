"""Helpers of the data-reader tests: real data folders and signals with known values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
DAMADICS = SHARED / "damadics-lublin-onehour"
STICTION = SHARED / "stictiongpt-plant"


@pytest.fixture
def damadics() -> Path:
    if not (DAMADICS / "OneHourTestData_ExampleII.mat").is_file():
        pytest.skip(
            "the DAMADICS one-hour record is not redistributed; put it in "
            "../shared/data/damadics-lublin-onehour to run this test"
        )
    return DAMADICS


@pytest.fixture
def stiction() -> Path:
    if not (STICTION / "stiction_data").is_dir():
        pytest.skip("the StictionGPT plant exports are not in ../shared/data/stictiongpt-plant")
    return STICTION


@pytest.fixture
def signals() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time (s), pressure (kPa) and position (fraction) of 50 samples at 0.5 s."""
    t = np.arange(50) * 0.5
    p = 20 + 80 * (0.5 + 0.4 * np.sin(t / 3))
    x = 0.5 + 0.3 * np.cos(t / 4)
    return t, p, x
