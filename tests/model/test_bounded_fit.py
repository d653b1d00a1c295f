"""Long records: the fit takes at most ``max_fit_samples`` training samples, as whole blocks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch._errors import ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor, load_model
from valvewatch.model._pieces import FIT_BLOCKS, bounded_pieces
from valvewatch.valve import simulate


def test_short_records_are_left_alone() -> None:
    u = [np.arange(100.0), np.arange(50.0)]
    y = [a + 1 for a in u]
    bu, by = bounded_pieces(u, y, 150, 3)
    assert bu is u and by is y


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    sizes=st.lists(st.integers(1, 5000), min_size=1, max_size=8),
    max_samples=st.integers(1000, 8000),
)
def test_blocks_are_bounded_disjoint_slices_spread_over_the_record(
    sizes: list[int], max_samples: int
) -> None:
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    u = [np.arange(offsets[j], offsets[j + 1], dtype=float) for j in range(len(sizes))]
    y = [-a for a in u]
    total = int(offsets[-1])
    bu, by = bounded_pieces(u, y, max_samples, 3)
    if total <= max_samples:
        assert bu is u
        return
    block = max_samples // FIT_BLOCKS
    got = np.concatenate(bu) if bu else np.zeros(0)
    assert got.size <= max_samples
    assert np.all(np.diff(got) > 0)  # in order, no sample twice
    for a, b in zip(bu, by, strict=True):
        assert a.size >= 3 and a.size <= block
        np.testing.assert_array_equal(b, -a)
        np.testing.assert_array_equal(np.diff(a), 1.0)  # consecutive samples
        j = int(np.searchsorted(offsets, a[0], side="right")) - 1
        assert a[-1] < offsets[j + 1]  # never across a segment boundary
    if len(sizes) == 1:
        assert len(bu) == FIT_BLOCKS and got[0] == 0 and got[-1] == total - 1


def _valve(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    return u, simulate(u, noise_std=0.002, rng=g)


def _model(**kw: object) -> NarxPredictor:
    return NarxPredictor(n_sigmoids=2, n_starts=1, max_iter=15, rng=0, **kw)  # type: ignore[arg-type]


def test_a_record_under_the_bound_fits_exactly_as_before() -> None:
    u, y = _valve(2400, 1)
    a = _model().fit(u, y)  # default bound 30 000: not reached
    b = _model(max_fit_samples=1800).fit(u, y)  # exactly the 1800 training samples
    np.testing.assert_array_equal(a.theta_, b.theta_)
    assert a.fit_result_.n_train == 1800 and a.fit_result_.n_train_offered is None


def test_a_long_record_is_fitted_on_blocks(tmp_path) -> None:
    u, y = _valve(16000, 2)
    lines: list[str] = []
    m = _model(max_fit_samples=3000, progress=lines.append).fit(u, y)
    fr = m.fit_result_
    assert fr.n_train == 3000 and fr.n_train_offered == 12000 and fr.train_segments == 10
    assert fr.n_val == 4000  # the validation quarter is used whole
    assert any("fitting on 3000 of them in 10 evenly spaced blocks" in t for t in lines)
    assert fr.validation_nrmse < 0.1
    again = load_model(m.save(tmp_path / "m.json"))
    assert again.fit_result_.n_train_offered == 12000 and again.max_fit_samples == 3000
    uv, yv = _valve(3000, 3)
    given = _model(max_fit_samples=3000).fit(u, y, uv, yv)
    assert given.fit_result_.n_train == 3000 and given.fit_result_.n_train_offered == 16000


def test_the_bound_is_checked() -> None:
    u, y = _valve(600, 1)
    with pytest.raises(ParameterError, match="max_fit_samples"):
        _model(max_fit_samples=10).fit(u, y)
