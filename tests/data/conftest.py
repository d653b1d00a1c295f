"""Helpers of the data-reader tests: signals with known values."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def signals() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time (s), pressure (kPa) and position (fraction) of 50 samples at 0.5 s."""
    t = np.arange(50) * 0.5
    p = 20 + 80 * (0.5 + 0.4 * np.sin(t / 3))
    x = 0.5 + 0.3 * np.cos(t / 4)
    return t, p, x
