"""Detection with a multi-input predictor: the extra inputs travel with the input."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.detection import (
    CommonThreshold,
    StreamingDetector,
    detect,
    extra_inputs_of,
    predictor_signature,
    residual,
)
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor


@pytest.fixture(scope="module")
def model_and_record() -> tuple[NarxPredictor, np.ndarray, np.ndarray, np.ndarray]:
    g = np.random.default_rng(0)
    n = 2400
    u, v = band_limited_uniform(n, rng=1), band_limited_uniform(n, rng=2)
    x = np.empty(n)
    x[0] = 0.5
    for k in range(1, n):
        x[k] = 0.5 + 0.4 * np.tanh(2.5 * (0.7 * (x[k - 1] - 0.5) + 0.6 * (u[k - 1] - 0.5)
                                         + 0.6 * (v[k - 1] - 0.5)))  # fmt: skip
    y = x + 0.002 * g.standard_normal(n)
    # three starts, as training does: one start from rng 0 stops in a local minimum (rms 0.06)
    # with some numpy releases
    m = NarxPredictor(na=1, nb=1, nk=1, n_sigmoids=4, n_starts=3, selection_starts=0, rng=0)
    m.fit(u[:1600], y[:1600], extra=v[:1600, None])
    return m, u[1600:], y[1600:], v[1600:, None]


def test_detect_passes_the_extra_inputs_segment_by_segment_and_window_by_window(
    model_and_record: tuple[NarxPredictor, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    m, u, y, v = model_and_record
    assert extra_inputs_of(m) == 1
    rule = CommonThreshold(1.0)
    segs = [(0, 400), (400, 800)]
    res = detect(m, u, y, rule, window=160, segments=segs, extra=v)
    for a, b in segs:  # each segment runs free on its own, with its own extra inputs
        r, _ = residual(m, u[a:b], y[a:b], v[a:b])
        assert np.array_equal(res.residual[a:b], r)
    win = detect(m, u, y, rule, window=160, restart="window", extra=v)
    for j, (a, b) in enumerate(zip(win.energies.start, win.energies.end, strict=True)):
        r, _ = residual(m, u[a:b], y[a:b], v[a:b])
        assert np.isclose(win.energies.residual[j], np.sum(r**2), rtol=1e-12, atol=0)
    # the residual is the measurement noise: 160 samples of 0.002**2
    assert float(np.max(res.energies.residual)) < 160 * (2 * 0.002) ** 2


def test_a_multi_input_predictor_needs_its_extra_inputs_and_has_a_signature(
    model_and_record: tuple[NarxPredictor, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    m, u, y, v = model_and_record
    with pytest.raises(ParameterError, match="extra measured input"):
        detect(m, u, y, CommonThreshold(1.0))
    with pytest.raises(ParameterError, match="shape"):
        residual(m, u, y, np.c_[v, v])
    assert len(predictor_signature(m)) == 16  # the probe runs with the extra inputs at 0.5
    with pytest.raises(ParameterError, match="streaming detector takes single-input"):
        StreamingDetector(m, CommonThreshold(1.0))
