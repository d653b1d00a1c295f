"""Fixtures of the DAMADICS actuator tests: the shared benchmark data, when it is present."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

_DEFAULT = Path(__file__).resolve().parents[3] / ".." / "shared" / "data"


def _shared() -> Path:
    return Path(os.environ.get("VALVEWATCH_SHARED_DATA", str(_DEFAULT)))


@pytest.fixture(scope="session")
def lublin_hour() -> dict[str, np.ndarray]:
    """The real hour of actuator 3 (DABLib Example II) as named columns in SI units."""
    scipy_io = pytest.importorskip("scipy.io")
    for rel in (
        "damadics-benchmark/DABLib/OneHourTestData_ExampleII.mat",
        "damadics-lublin-onehour/OneHourTestData_ExampleII.mat",
    ):
        path = _shared() / rel
        if path.is_file():
            break
    else:
        pytest.skip(
            "the DAMADICS one-hour record (OneHourTestData_ExampleII.mat) is not in the shared "
            "data folder; set VALVEWATCH_SHARED_DATA or put it beside the project to run this test"
        )
    m = scipy_io.loadmat(path)["OneHourTestData_ExampleII"]
    return {
        "t": m[0],
        "p1_pa": m[1] * 1e3,
        "p2_pa": m[2] * 1e3,
        "t1_degc": m[3],
        "flow_t_per_h": m[4],
        "cv": m[5] / 100.0,
        "x": m[6] / 100.0,
    }
