"""The compiled batch path: parallel equals serial bit for bit, out= buffers, chunked noise,
fork."""

from __future__ import annotations

import multiprocessing
import threading

import numba
import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, quantise, simulate
from valvewatch.valve import _kernel as kern
from valvewatch.valve import _simulator as sim


@pytest.fixture(autouse=True)
def compiled(monkeypatch):
    """These tests are about numba's kernels: no simulation runs in Python here."""
    monkeypatch.setattr(sim, "PYTHON_RUN_LIMIT", 0)


def _batch(nv=16, n=3000, seed=0):
    g = np.random.default_rng(seed)
    u = np.stack([band_limited_uniform(n, low=-0.1, high=1.1, rng=g) for _ in range(nv)])
    params = [
        ValveParams(stroke_time_s=ts, time_constant_s=tc, friction=f)
        for ts, tc, f in zip(
            g.uniform(0.5, 5, nv), g.uniform(0.2, 2, nv), g.uniform(0, 0.15, nv), strict=True
        )
    ]
    kinds = [
        [],
        [FaultSpec("friction", 0.12, 100, 700)],
        [FaultSpec("pressure_offset", -6.0, 0, 300), FaultSpec("sensor_bias", 0.01, 50)],
        [FaultSpec("pressure_offset", 4.0, 900)],
    ]
    faults = [kinds[i % len(kinds)] for i in range(nv)]
    return u, params, faults


@pytest.fixture
def spy_parallel(monkeypatch):
    """Count launches of the parallel kernel, and use it for any batch of two or more."""
    calls = []
    original = kern._simulate_kernel_parallel

    def spy(*args):
        calls.append(args[0].shape)
        return original(*args)

    monkeypatch.setattr(kern, "_simulate_kernel_parallel", spy)
    monkeypatch.setattr(kern, "_PARALLEL_MIN_SAMPLES", 0)
    return calls


def test_parallel_kernel_equals_serial_kernel_bit_for_bit(spy_parallel):
    u, params, faults = _batch()
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        serial = simulate(u, params, faults=faults, noise_std=0.003, adc_bits=12, rng=5)
        assert spy_parallel == []  # one thread: the serial kernel
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        par = simulate(u, params, faults=faults, noise_std=0.003, adc_bits=12, rng=5)
    finally:
        numba.set_num_threads(before)
    if numba.config.NUMBA_NUM_THREADS > 1:
        assert spy_parallel == [u.shape]
    assert par.tobytes() == serial.tobytes()
    # and each valve equals its own one-valve (serial) run
    for i in (0, 1, 2, 3, 15):
        one = simulate(u[i], params[i], faults=faults[i])
        assert one.tobytes() == simulate(u, params, faults=faults)[i].tobytes()


def test_the_kernels_agree_when_called_directly():
    u, params, faults = _batch(nv=7, n=2000, seed=3)
    amount, start, ramp = sim._encode_faults([tuple(f) for f in faults], params)
    args = (
        u,
        np.clip(u[:, 0], 0, 1),
        np.array([p.stroke_time_s for p in params]),
        np.array([p.time_constant_s for p in params]),
        np.array([p.friction for p in params]),
        amount,
        start,
        ramp,
        0.1,
    )
    a, b = np.empty_like(u), np.empty_like(u)
    fa, fb = np.zeros(7, np.bool_), np.zeros(7, np.bool_)
    kern._simulate_kernel(*args, a, fa)
    kern._simulate_kernel_parallel(*args, b, fb)
    assert a.tobytes() == b.tobytes()
    assert fa.all() and fb.all()


def test_small_batches_and_single_valves_stay_serial(monkeypatch):
    calls = []
    monkeypatch.setattr(kern, "_simulate_kernel_parallel", lambda *a: calls.append(1))
    simulate(np.full(500_000, 0.5))
    simulate(np.full((3, 1000), 0.5))
    assert calls == []


def test_out_receives_the_result():
    u, params, faults = _batch(nv=5, n=1000)
    expected = simulate(u, params, faults=faults, noise_std=0.01, adc_bits=10, rng=2)
    buf = np.full_like(u, np.nan)
    got = simulate(u, params, faults=faults, noise_std=0.01, adc_bits=10, rng=2, out=buf)
    assert got is buf
    assert buf.tobytes() == expected.tobytes()
    one = np.empty(1000)
    assert simulate(u[1], params[1], faults=faults[1], out=one) is one
    np.testing.assert_array_equal(one, simulate(u[1], params[1], faults=faults[1]))


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda u: np.empty((4, 99)), r"shape \(4, 100\)"),
        (lambda u: np.empty(400).reshape(4, 100)[:, ::-1], "C-contiguous"),
        (lambda u: np.empty((100, 4)).T, "C-contiguous"),
        (lambda u: np.empty((4, 100), np.float32), "float64"),
        (lambda u: np.empty((4, 100)).tolist(), "numpy array"),
        (lambda u: u, "share memory"),
        (lambda u: np.empty((4, 100))[None][0].view(), None),
    ],
)
def test_out_is_validated(make, match):
    u = np.full((4, 100), 0.5)
    out = make(u)
    if match is None:  # a valid view is accepted
        assert simulate(u, out=out) is out
        return
    with pytest.raises(ParameterError, match="'out'") as info:
        simulate(u, out=out)
    assert info.match(match)


def test_out_must_be_writeable_and_is_checked_before_work():
    u = np.full((2, 50), 0.5)
    ro = np.zeros((2, 50))
    ro.flags.writeable = False
    with pytest.raises(ParameterError, match="writeable"):
        simulate(u, out=ro)
    np.testing.assert_array_equal(ro, 0.0)
    with pytest.raises(ParameterError, match="adc_bits"):
        simulate(u, adc_bits=0, out=np.zeros((2, 50)))


def test_quantise_into_a_buffer():
    y = np.linspace(-0.2, 1.2, 57)
    buf = np.empty(57)
    assert quantise(y, 6, out=buf) is buf
    np.testing.assert_array_equal(buf, quantise(y, 6))
    quantise(buf, 6, out=buf)  # in place is allowed
    np.testing.assert_array_equal(buf, quantise(y, 6))
    with pytest.raises(ParameterError, match="'out'"):
        quantise(y, 6, out=np.empty(56))


def test_chunked_noise_equals_one_draw_of_the_whole_array():
    u = np.stack([band_limited_uniform(40_000, rng=i) for i in range(3)])  # 120 000 > a chunk
    assert u.size > sim._NOISE_CHUNK
    clean = simulate(u)
    noisy = simulate(u, noise_std=0.004, rng=11)
    expected = clean + np.random.default_rng(11).normal(0.0, 0.004, size=u.shape)
    assert noisy.tobytes() == expected.tobytes()


def test_non_finite_inputs_are_found_by_the_kernel():
    u = np.full((3, 200), 0.4)
    for i, k, v in [(1, 199, np.nan), (2, 0, np.inf), (0, 57, -np.inf)]:
        bad = u.copy()
        bad[i, k] = v
        with pytest.raises(ParameterError, match=r"'u' parameter must be finite.*NaN"):
            simulate(bad)


def _child(q, u):
    q.put(simulate(u).tobytes())


def test_a_forked_child_of_a_parallel_parent_still_simulates(spy_parallel):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread: no parallel kernel to fork from")
    u = np.random.default_rng(0).uniform(0, 1, (4, 5000))
    expected = simulate(u).tobytes()
    assert spy_parallel  # the parent's numba threads are running
    ctx = multiprocessing.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_child, args=(q, u))
    p.start()
    try:
        got = q.get(timeout=60)  # before join: the child exits once its result is read
    finally:
        p.join(10)
        if p.is_alive():
            p.kill()
    assert p.exitcode == 0
    assert got == expected


def test_concurrent_callers_get_the_right_answers(monkeypatch):
    # one caller takes the threads, the others run the serial kernel, without the GIL
    monkeypatch.setattr(kern, "_PARALLEL_MIN_SAMPLES", 0)
    u, params, faults = _batch(nv=6, n=20_000, seed=9)
    expected = simulate(u, params, faults=faults).tobytes()
    results, errors = [], []

    def work():
        try:
            for _ in range(5):
                results.append(simulate(u, params, faults=faults).tobytes())
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors
    assert len(results) == 20 and all(r == expected for r in results)
