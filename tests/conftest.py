"""Fixtures shared by every test folder: the real data records beside the project, and the
Hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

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


# Hypothesis: derandomised and without an example database in CI (CI=true), so a run is a
# pure function of the code; locally the default random search keeps looking for new cases.
# Select a profile explicitly with ``pytest --hypothesis-profile=ci``.
settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
