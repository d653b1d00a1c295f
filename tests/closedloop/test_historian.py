"""The historian's artefacts and sampling, and the simulator's seeds: known answers."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.closedloop import Historian, LoadDisturbance, simulate_loop

LOAD = LoadDisturbance(walk_std=0.2)


def _loop(historian=None, rng=5, duration=1200.0, dt=0.1):
    h = Historian() if historian is None else historian
    return simulate_loop(duration, dt=dt, load=LOAD, historian=h, rng=rng)


def test_the_same_seed_gives_the_same_record_and_another_seed_another():
    a, b, c = _loop(rng=5), _loop(rng=5), _loop(rng=6)
    for name in ("sp", "pv", "op", "position"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.sp, c.sp)
    assert a.settings["seed"] == 5


def test_artefacts_leave_the_loop_and_its_schedules_alone():
    plain = _loop()
    spiky = _loop(Historian(spike_fraction=0.01, position_noise_std=0.003, quantum=0.005))
    for name in ("sp", "pv", "op"):
        assert np.array_equal(getattr(plain, name), getattr(spiky, name))
    assert np.array_equal(plain.trace.position, spiky.trace.position)


@pytest.mark.parametrize("quantum", [0.001, 0.005])
def test_quantised_positions_lie_on_the_grid(quantum):
    rec = _loop(Historian(quantum=quantum, position_noise_std=0.002))
    steps = rec.position / quantum
    assert np.allclose(steps, np.round(steps), atol=1e-6)
    assert np.max(np.abs(rec.position - rec.trace.measured)) < quantum / 2 + 0.002 * 6


def test_spike_count_and_size():
    plain = _loop()
    rec = _loop(Historian(spike_fraction=0.01, spike_size=(0.02, 0.10)))
    n = rec.n_samples
    assert rec.spikes.sum() == round(0.01 * n)
    changed = rec.position != plain.position
    assert np.array_equal(changed, rec.spikes)
    jump = np.abs(rec.position - plain.position)[rec.spikes]
    clipped = (rec.position[rec.spikes] == 0.0) | (rec.position[rec.spikes] == 1.0)
    assert np.all((jump[~clipped] >= 0.02 - 1e-12) & (jump[~clipped] <= 0.10 + 1e-12))


def test_frozen_stretches_hold_the_first_value():
    rec = _loop(Historian(frozen_per_hour=3, frozen_s=30.0), duration=3600.0)
    edges = np.diff(np.r_[0, rec.frozen.astype(int), 0])
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    assert 1 <= starts.size <= 3  # three stretches of 300 samples, possibly overlapping
    assert rec.frozen.sum() <= 3 * 300
    for a, b in zip(starts, stops, strict=True):
        assert np.all(rec.position[a:b] == rec.position[a])
    assert not np.any(rec.spikes & rec.frozen)


@pytest.mark.parametrize("mode", ["hold", "mean"])
def test_historian_sampling_from_the_finer_step(mode):
    rec = _loop(Historian(sample_s=1.0, sampling=mode))
    assert rec.dt == pytest.approx(1.0) and rec.n_samples == 1200
    assert np.allclose(np.diff(rec.time_s), 1.0)
    tr = rec.trace
    if mode == "hold":
        assert np.array_equal(rec.position, tr.measured[::10])
        assert np.array_equal(rec.op, tr.op[::10])
    else:
        assert np.allclose(rec.position, tr.measured.reshape(-1, 10).mean(axis=1))
        assert np.allclose(rec.pv, tr.pv_measured.reshape(-1, 10).mean(axis=1))


def test_historian_refuses_an_interval_off_the_step_and_unknown_columns():
    with pytest.raises(ParameterError, match="whole multiple"):
        _loop(Historian(sample_s=0.25))
    with pytest.raises(ParameterError, match="column"):
        _loop(Historian(spike_fraction=0.01, columns=("flow",)))


def test_spikes_and_freezes_on_the_process_variable_too():
    rec = _loop(Historian(spike_fraction=0.02, columns=("position", "pv")))
    plain = _loop()
    assert np.array_equal(rec.pv != plain.pv, rec.spikes)
