"""A training record's validation part (:func:`valvewatch.pipeline.split_training_record`)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import DataError, ParameterError
from valvewatch.data import Dataset
from valvewatch.pipeline import split_training_record, training_minimum

MINIMUM = training_minimum(n_sigmoids=2)


def _rec(n: int, **kw) -> Dataset:
    u = np.linspace(0.0, 1.0, n)
    return Dataset(u=u, y=u, dt=0.1, source="r.csv", **kw)


def test_the_last_fraction_is_held_out_and_a_validation_record_is_taken_as_it_is() -> None:
    n = MINIMUM.total(0.25) + 100
    train, val = split_training_record(_rec(n), val_fraction=0.25, minimum=MINIMUM, min_len=20)
    assert train.n_samples + val.n_samples == n
    assert val.n_samples == pytest.approx(0.25 * n, abs=1)
    np.testing.assert_array_equal(val.u, _rec(n).u[train.n_samples :])
    ds, other = _rec(50), _rec(60)
    assert split_training_record(ds, other, val_fraction=0.25, minimum=MINIMUM, min_len=20) == (
        ds,
        other,
    )


def test_a_record_too_short_to_hold_out_from_is_refused() -> None:
    n = MINIMUM.total(0.25) - 1
    with pytest.raises(DataError, match=rf"^a\.csv: too few samples to train on: {n} samples"):
        split_training_record(
            _rec(n), val_fraction=0.25, minimum=MINIMUM, min_len=20, source="a.csv"
        )
    # segments too short for a piece on both sides of the cut: the held-out part is refused
    n = MINIMUM.total(0.25) + 100
    segs = tuple((a, min(a + 30, n)) for a in range(0, n, 30))
    with pytest.raises(ParameterError, match=r"give --validation FILE$"):
        split_training_record(
            _rec(n, segments=segs), val_fraction=0.25, minimum=MINIMUM, min_len=40
        )
