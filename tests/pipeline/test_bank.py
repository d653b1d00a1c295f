"""A residual bank beside one record, from Python (:func:`valvewatch.pipeline.detect_bank`)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError
from valvewatch.data import Dataset, ReadOptions
from valvewatch.detection import CommonThreshold, detector_config
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import BankMember, ResidualBank, ValveModel
from valvewatch.pipeline import bank_windows, data_mapping, detect_bank, detect_record
from valvewatch.valve import simulate


@pytest.fixture(scope="module")
def bank(small_model) -> ResidualBank:
    """Two members of the same predictor: X fires on every window, F on none."""
    m, _ = small_model
    ds = Dataset(u=np.linspace(0, 1, 10), y=np.linspace(0, 1, 10), dt=0.1)

    def member(name: str, threshold: float) -> BankMember:
        rule = detector_config(CommonThreshold(threshold), window=160, dt=0.1)
        rule["false_alarm_rate"] = 0.005  # the bank's 1 % shared by two
        mapping = data_mapping(ds, ReadOptions(output_col=name), "train.csv")
        return BankMember(name, ValveModel(m, detector=rule, data_mapping=mapping))

    return ResidualBank((member("X", 1e-12), member("F", 1e9)), 0.01, 160)


@pytest.fixture(scope="module")
def record() -> Dataset:
    g = np.random.default_rng(8)
    u = band_limited_uniform(800, rng=g)
    return Dataset(u=u, y=simulate(u, noise_std=0.002, rng=g), dt=0.1, source="r.csv")


def test_each_member_is_scored_as_alone_and_the_bank_fires_when_any_does(bank, record):
    asked: list[str] = []

    def read(member: BankMember) -> tuple[Dataset, None]:
        asked.append(member.name)
        return record, None

    results = detect_bank(bank, read, step=80)
    assert asked == ["X", "F"] and list(results) == ["X", "F"]
    alone = detect_record(bank.members[0].model, record, step=80).result
    np.testing.assert_array_equal(results["X"].energies.start, alone.energies.start)
    np.testing.assert_allclose(results["X"].energies.residual, alone.energies.residual)
    rows = bank_windows(results)
    assert len(rows) == len(alone.energies.start) == 9
    assert all(r["fired"] == ["X"] and r["faulty"] for r in rows)
    assert set(rows[0]["energy_residual"]) == {"X", "F"} and rows[0]["verdict"] == "faulty"
    quiet = bank_windows({"F": results["F"]})
    assert not any(r["faulty"] for r in quiet) and quiet[0]["fired"] == []


def test_a_record_too_short_or_seen_on_other_windows_is_refused(bank, record) -> None:
    short = Dataset(u=record.u[:100], y=record.y[:100], dt=0.1)
    with pytest.raises(DataError, match=r"^d\.csv: no window of 160 samples .* residual X"):
        detect_bank(bank, lambda m: (short, None), names=("b.json", "d.csv"))
    split = Dataset(u=record.u, y=record.y, dt=0.1, segments=((0, 170), (170, 800)))
    recs = {"X": record, "F": split}
    with pytest.raises(DataError, match="the residual F is scored on other windows than X"):
        detect_bank(bank, lambda m: (recs[m.name], None))
