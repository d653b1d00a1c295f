"""The monitor's tests take the suite's small model (``tests/conftest.py``); each test gets
its own copy of the model file, which some of them change."""

from __future__ import annotations

import shutil

import pytest


@pytest.fixture
def model_file(tmp_path, small_model_file):
    path = tmp_path / "v.json"
    shutil.copyfile(small_model_file, path)
    return path
