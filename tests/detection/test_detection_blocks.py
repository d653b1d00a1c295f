"""The free run in blocks: a long record is predicted a block at a time, each block
started from the end state of the one before, and its windows are those of one run."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.detection import CommonThreshold, detect
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import FaultSpec, simulate


@pytest.fixture(scope="module")
def ensemble() -> NarxPredictor:
    """An ensemble: each member carries its own recurrence from block to block."""
    g = np.random.default_rng(3)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)
    other = m.theta_ * (1.0 + 0.01 * np.random.default_rng(4).standard_normal(m.theta_.size))
    m.members_ = np.stack([m.theta_, other, 0.5 * (m.theta_ + other)])  # three members
    return m


@pytest.fixture(scope="module")
def record() -> tuple[np.ndarray, np.ndarray]:
    """A record whose second half has a friction fault (so some windows are faulty)."""
    u = band_limited_uniform(6000, rng=11)
    y = simulate(u, noise_std=0.002, rng=12, faults=[FaultSpec("friction", 0.1, start_sample=3000)])
    return u, y


def _same(a, b) -> None:
    e, f = a.energies, b.energies
    for name in ("start", "end", "input", "output", "residual", "input_centred",
                 "output_centred"):  # fmt: skip
        assert np.array_equal(getattr(e, name), getattr(f, name)), name
    assert np.array_equal(a.score, b.score) and np.array_equal(a.faulty, b.faulty)
    assert a.summary() == b.summary()


@pytest.mark.parametrize(("step", "block"), [(None, 160), (None, 500), (40, 170), (100, 1000)])
def test_small_blocks_give_the_windows_of_one_run_bit_for_bit(ensemble, record, step, block):
    assert ensemble.network_.members.shape[0] == 3
    u, y = record
    segs = [(0, 2500), (2600, 6000)]  # a gap: each segment starts its own run
    first = detect(ensemble, u, y, CommonThreshold(1.0), step=step, segments=segs)
    rule = CommonThreshold(float(np.median(first.energies.residual)))  # half the windows
    whole = detect(ensemble, u, y, rule, step=step, segments=segs, block=10**9)
    blocks = detect(ensemble, u, y, rule, step=step, segments=segs, block=block)
    _same(whole, blocks)
    assert 0 < int(whole.faulty.sum()) < whole.n_windows
    assert np.array_equal(whole.prediction, blocks.prediction, equal_nan=True)
    lean = detect(ensemble, u, y, rule, step=step, segments=segs, block=block, keep_signals=False)
    _same(whole, lean)
    assert lean.prediction.size == 0 and lean.residual.size == 0 and lean.n_samples == u.size


def test_the_blocks_of_a_free_run_join_into_the_whole_run(ensemble, record):
    u, y = record
    whole = ensemble.predict(u, y_init=y[:2])
    for stops in ([3, u.size], [160, 161, 5000, u.size], [*range(700, u.size, 700), u.size]):
        got = np.concatenate(list(ensemble.free_run_blocks(u, y_init=y[:2], stops=stops)))
        assert np.array_equal(got, whole)
    with pytest.raises(ValueError, match="stops"):
        next(ensemble.free_run_blocks(u, y_init=y[:2], stops=[100, 50, u.size]))
