"""The Python kernel gives the compiled kernel's numbers bit for bit; which one runs when."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate, step, step_compiled
from valvewatch.valve import _kernel as kern
from valvewatch.valve import _kernel_python as kpy
from valvewatch.valve import _simulator as sim

SRC = Path(__file__).resolve().parents[2] / "src"


def _args(nv, n, seed, *, faults=True):
    """The kernels' arguments for a batch of random valves, inputs beyond 0..1, and faults."""
    g = np.random.default_rng(seed)
    u = np.stack([band_limited_uniform(n, low=-0.1, high=1.1, rng=g) for _ in range(nv)])
    u[:, : n // 10] = g.uniform(0.3, 0.7, (nv, 1))  # some rest at the start
    params = [
        ValveParams(stroke_time_s=ts, time_constant_s=tc, friction=f)
        for ts, tc, f in zip(
            g.uniform(0.3, 5, nv), g.uniform(0.1, 3, nv), g.uniform(0, 0.15, nv), strict=True
        )
    ]
    kinds = [
        [],
        [FaultSpec("friction", 0.12, 100, 700)],
        [FaultSpec("pressure_offset", -6.0, 0, 300), FaultSpec("sensor_bias", 0.01, 50)],
        [FaultSpec("pressure_offset", 4.0, 900), FaultSpec("friction", 0.02)],
    ]
    fl = [tuple(kinds[i % len(kinds)]) if faults else () for i in range(nv)]
    amount, start, ramp = sim._encode_faults(fl, params)
    start -= 40  # the faults counted from sample 40 of a longer record
    y0 = g.uniform(0, 1, nv)
    ts = np.array([p.stroke_time_s for p in params])
    tc = np.array([p.time_constant_s for p in params])
    f0 = np.array([p.friction for p in params])
    return u, y0, ts, tc, f0, (amount, start, ramp)


@pytest.mark.parametrize(("dt", "seed"), [(0.1, 0), (1.0, 1), (0.01, 2), (2.5, 3)])
def test_the_python_kernel_equals_the_compiled_kernel_bit_for_bit(dt, seed):
    u, y0, ts, tc, f0, channels = _args(12, 2500, seed)
    a, b = np.empty_like(u), np.empty_like(u)
    fa = kern._run_kernel(u, y0, ts, tc, f0, channels, dt, a)
    fb = kpy.run_python(u, y0, ts, tc, f0, channels, dt, b)
    assert a.tobytes() == b.tobytes()
    assert fa.tolist() == fb.tolist() == [True] * 12
    assert np.ptp(a, axis=1).min() > 0.1  # the valves moved: the test saw all regions


@settings(max_examples=300, deadline=None)
@given(
    y=st.floats(0, 1),
    d=st.floats(-0.2, 1.2),
    ts=st.floats(0.05, 20),
    tc=st.floats(0.01, 10),
    f=st.floats(0, 0.3),
    dt=st.sampled_from([0.01, 0.1, 0.5, 1.0, 10.0]),
)
def test_one_step_equals_the_compiled_step(y, d, ts, tc, f, dt):
    decay = math.exp(-dt / tc)
    assert kpy.step(y, d, ts, tc, f, dt, decay) == step_compiled(y, d, ts, tc, f, dt, decay)
    p = ValveParams(stroke_time_s=ts, time_constant_s=tc, friction=f)
    assert step(y, d, p, dt) == step_compiled(y, d, ts, tc, f, dt, decay)


def test_non_finite_inputs_are_found_by_the_python_kernel():
    u, y0, ts, tc, f0, channels = _args(4, 300, 5)
    u[1, 299], u[2, 0], u[3, 7] = np.nan, np.inf, -np.inf
    got = kpy.run_python(u, y0, ts, tc, f0, channels, 0.1, np.empty_like(u))
    assert got.tolist() == [True, False, False, False]


def test_simulate_runs_in_python_until_the_limit_then_compiled(monkeypatch):
    monkeypatch.setattr(sim, "_loaded", False)
    monkeypatch.setattr(sim, "_kernel_loaded", lambda: False)
    monkeypatch.setattr(sim, "_python_samples", 0)
    monkeypatch.setattr(sim, "PYTHON_RUN_LIMIT", 5000)
    compiled = []
    original = kern._run_kernel

    def spy(u, *rest):
        compiled.append(u.shape)
        return original(u, *rest)

    monkeypatch.setattr(kern, "_run_kernel", spy)
    u = band_limited_uniform(3000, rng=1)
    first = simulate(u, noise_std=0.001, rng=2)  # 3000 of 5000: Python
    assert compiled == [] and sim._python_samples == 3000
    second = simulate(u, noise_std=0.001, rng=2)  # 6000 > 5000: compiled
    assert compiled == [(1, 3000)] and sim._python_samples == 3000
    assert first.tobytes() == second.tobytes()


def test_a_short_simulation_in_a_fresh_process_imports_no_numba():
    code = (
        "import sys\nimport numpy as np\nfrom valvewatch.valve import simulate, step, fault_kinds\n"
        "y = simulate(np.full((3, 5000), 0.7), faults=[__import__('valvewatch.valve').valve"
        ".FaultSpec('friction', 0.02, 100)], y0=0.2)\n"
        "assert y.shape == (3, 5000) and step(0.5, 0.9) > 0.5 and fault_kinds('damadics')\n"
        "print(sorted(m for m in sys.modules if m.startswith(('numba', 'scipy',"
        " 'valvewatch.valve.damadics._'))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "['valvewatch.valve.damadics._faults']"
