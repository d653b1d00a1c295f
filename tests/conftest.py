"""Fixtures shared by every test folder: the real data records beside the project."""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
DAMADICS = SHARED / "damadics-lublin-onehour"
STICTION = SHARED / "stictiongpt-plant"


@pytest.fixture(scope="session")
def damadics() -> Path:
    if not (DAMADICS / "OneHourTestData_ExampleII.mat").is_file():
        pytest.skip(
            "the DAMADICS one-hour record is not redistributed; put it in "
            "../shared/data/damadics-lublin-onehour to run this test"
        )
    return DAMADICS


@pytest.fixture(scope="session")
def stiction() -> Path:
    if not (STICTION / "stiction_data").is_dir():
        pytest.skip("the StictionGPT plant exports are not in ../shared/data/stictiongpt-plant")
    return STICTION
