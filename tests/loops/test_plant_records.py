"""The 80 labelled plant records: what the combined verdict finds, and the shipped thresholds."""

from __future__ import annotations

import pandas as pd
import pytest

from valvewatch.data import read_loop
from valvewatch.loops import CANNOT_TELL, STICTION, Thresholds, check_loop, tune_thresholds


@pytest.fixture(scope="module")
def plant(stiction):
    index = pd.read_csv(stiction / "index.csv")
    checks = [check_loop(read_loop(stiction / f)) for f in index.file]
    return index, checks


@pytest.mark.slow
def test_the_combined_verdict_on_the_plant_records(plant):
    index, checks = plant
    sticky = index.label == "stiction"
    called = pd.Series([c.verdict.verdict == STICTION for c in checks])
    assert called[sticky].sum() >= 29  # of 35 (30 when this was written)
    assert called[~sticky].sum() <= 1  # of 45 (none when this was written)
    # the loop whose PV is a constant 3.5e-44 (a dead transmitter) carries no evidence
    for c, tag in zip(checks, index.tag, strict=True):
        if tag.endswith("FIC10112"):
            assert c.verdict.verdict == CANNOT_TELL and "PV does not move" in c.verdict.reason
    sizes = [c.size_pct for c, s in zip(checks, sticky, strict=True) if s and c.size_pct]
    assert all(0 < s < 100 for s in sizes)


@pytest.mark.slow
def test_the_shipped_thresholds_are_those_tuned_on_the_plant_records(plant):
    index, checks = plant
    assert tune_thresholds(checks, list(index.label == "stiction")) == Thresholds()
