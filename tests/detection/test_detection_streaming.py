"""Streaming detection equals detection on the whole record, whatever the chunking."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.detection import (
    CommonThreshold,
    OneClassThreshold,
    StreamingDetector,
    detect,
    windowed_energies,
)
from valvewatch.evaluation import PhysicalPredictor
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import FaultSpec, ValveParams, simulate


@pytest.fixture(scope="module")
def narx():
    g = np.random.default_rng(0)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    return NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)


def _record(seed: int, n: int = 900):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = simulate(
        u, faults=[FaultSpec("pressure_offset", -3.0, start_sample=n // 2)], noise_std=0.002, rng=g
    )
    return u, y


def _stream(det, u, y, sizes):
    out, k, i = [], 0, 0
    while k < u.size:
        n = sizes[i % len(sizes)]
        out += det.update(u[k : k + n], y[k : k + n])
        k, i = k + n, i + 1
    return out


@settings(max_examples=25, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 200), min_size=1, max_size=8), step=st.sampled_from([None, 50])
)
def test_chunked_stream_equals_batch_detection(narx, sizes, step):
    u, y = _record(1)
    rule = CommonThreshold(0.01)
    batch = detect(narx, u, y, rule, step=step)
    got = _stream(StreamingDetector(narx, rule, step=step), u, y, sizes)
    assert [v.start for v in got] == batch.energies.start.tolist()
    np.testing.assert_allclose(
        [v.energy_residual for v in got], batch.energies.residual, rtol=1e-12, atol=1e-15
    )
    np.testing.assert_allclose([v.energy_input for v in got], batch.energies.input, rtol=1e-12)
    assert [v.faulty for v in got] == batch.faulty.tolist()


def test_sample_by_sample_with_the_physical_model_and_reset():
    pp = PhysicalPredictor(ValveParams(friction=0.045))
    u, y = _record(2, 700)
    uc = band_limited_uniform(8000, rng=3)
    yc = simulate(uc, noise_std=0.002, rng=4)
    rule = OneClassThreshold(0.05).fit(windowed_energies(pp, uc, yc, window=100, step=20)[0])
    det = StreamingDetector(pp, rule, window=100)
    got = _stream(det, u, y, [1])
    assert len(got) == 7 and det.n_seen == 700
    batch = detect(pp, u, y, rule, window=100)
    assert [v.faulty for v in got] == batch.faulty.tolist()
    assert got[-1].faulty and not got[0].faulty
    det.reset()
    assert det.update(u[:99], y[:99]) == [] and len(det.update(u[99:100], y[99:100])) == 1


def test_stream_rejects_bad_samples(narx):
    det = StreamingDetector(narx, CommonThreshold(0.01))
    with pytest.raises(ParameterError, match="one length"):
        det.update(np.zeros(3), np.zeros(2))
    with pytest.raises(ParameterError, match="reset"):
        det.update([np.nan], [0.5])
    assert det.update([], []) == []


# --- resumable state -------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(cut=st.integers(0, 900), step=st.sampled_from([None, 50]))
def test_state_round_trip_resumes_exactly(narx, cut, step):
    import json

    u, y = _record(2)
    rule = CommonThreshold(0.01)
    whole = StreamingDetector(narx, rule, step=step).update(u, y)
    a = StreamingDetector(narx, rule, step=step)
    first = a.update(u[:cut], y[:cut])
    saved = json.loads(json.dumps(a.state()))
    b = StreamingDetector.from_state(narx, rule, saved)
    assert first + b.update(u[cut:], y[cut:]) == whole


def test_from_state_refuses_malformed_or_mismatched(narx):
    from valvewatch import DataError

    rule = CommonThreshold(0.01)
    det = StreamingDetector(narx, rule)
    det.update(*_record(3, 300))
    good = det.state()
    with pytest.raises(DataError, match="version"):
        StreamingDetector.from_state(narx, rule, {**good, "version": 99})
    with pytest.raises(DataError, match="lags"):
        StreamingDetector.from_state(narx, rule, {**good, "lag": 7})
    with pytest.raises(DataError, match="buffer sizes"):
        StreamingDetector.from_state(narx, rule, {**good, "u": good["u"][:-1]})
    with pytest.raises(DataError, match="malformed"):
        StreamingDetector.from_state(narx, rule, {k: v for k, v in good.items() if k != "r"})
