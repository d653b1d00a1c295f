"""SignalTrack.take: the values on the monitor's grid are the file path's resampling."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.data._time import resample_one
from valvewatch.live.monitor._signal_track import SNAP_S, SignalTrack

ANCHOR = 1_797_292_800.0


def _reference(t, v, dt, k0, k1, max_gap, policy):
    """The general path alone: snap, resample, keep what the next call can need."""
    t = np.asarray(t)
    kk = np.rint((t - ANCHOR) / dt)
    on = ANCHOR + kk * dt
    t = np.where(np.abs(t - on) <= SNAP_S, on, t)
    grid = ANCHOR + np.arange(k0, k1, dtype=np.float64) * dt
    g, _ = resample_one(t, np.asarray(v), grid, dt=dt, max_gap=max_gap, policy=policy)
    nxt = ANCHOR + k1 * dt
    keep = max(0, int(np.searchsorted(t, nxt + 1e-6 * dt, side="right")) - 1)
    return g, keep


@settings(max_examples=200, deadline=None)
@given(
    dt=st.sampled_from([0.1, 1.0, 0.25]),
    first=st.integers(-3, 3),
    steps=st.lists(st.sampled_from([1, 1, 1, 1, 2, 5]), min_size=1, max_size=60),
    jitter=st.lists(st.sampled_from([0.0, 0.0, 0.0, 1e-6, -1e-6, 0.3]), max_size=60),
    k0=st.integers(0, 3),
    n=st.integers(1, 70),
    policy=st.sampled_from(["linear", "previous"]),
)
def test_take_equals_the_general_resampling(dt, first, steps, jitter, k0, n, policy):
    k = np.cumsum([first, *steps])  # grid steps with holes (2, 5: missing samples)
    j = np.resize(np.asarray(jitter or [0.0]), k.size)
    t = ANCHOR + k * dt + j * dt * (np.abs(j) > 1e-3) + j * (np.abs(j) <= 1e-3)
    t = np.maximum.accumulate(t)
    keep_t = np.r_[True, np.diff(t) > 0]
    t = t[keep_t]
    v = np.sin(np.arange(t.size) * 0.7) * 40 + 50
    s = SignalTrack(t=t.tolist(), v=v.tolist())
    got = s.take(ANCHOR, dt, k0, k0 + n, max_gap=2.5 * dt, policy=policy)
    want, keep = _reference(t, v, dt, k0, k0 + n, 2.5 * dt, policy)
    np.testing.assert_array_equal(got, want)
    assert s.t == t[keep:].tolist() and s.v == v[keep:].tolist()


def test_take_on_a_regular_stream_gives_its_samples_and_keeps_the_last_used():
    dt = 1.0
    t = ANCHOR + np.arange(10) * dt
    s = SignalTrack(t=t.tolist(), v=list(range(10)))
    assert s.take(ANCHOR, dt, 2, 6, max_gap=1.5, policy="linear").tolist() == [2, 3, 4, 5]
    # the sample at grid point 6 (the next call's first) and all after it are kept
    assert s.v == [6, 7, 8, 9]
    # past the last sample there is no value
    got = s.take(ANCHOR, dt, 6, 12, max_gap=1.5, policy="linear")
    assert got[:4].tolist() == [6, 7, 8, 9] and np.isnan(got[4:]).all()
