"""Exact per-sample solution of the paper's Appendix A valve: the numba kernels.

With ``e = d - y`` the error between the demanded and the actual stem position
and ``a = |e| - F`` the part of it that overcomes Coulomb friction, the stem
moves as

* ``dy/dt = sign(e) / Ts``            when ``a > Tc/Ts`` (velocity limited),
* ``dy/dt = sign(e) * a / Tc``        when ``0 < a <= Tc/Ts`` (first order),
* ``dy/dt = 0``                       when ``a <= 0`` (stuck).

Under a zero-order-hold input the demand ``d`` is constant over a sample, so
``a`` decreases monotonically: linearly at ``1/Ts`` in the first region, then
exponentially with time constant ``Tc``; it never changes sign. Each sample is
therefore solved in closed form, including the crossing from the
velocity-limited into the first-order region inside one sample. Because the
motion is monotonic within a sample, clipping the end position to the travel
limits 0..1 equals clipping the whole trajectory.
"""

from __future__ import annotations

import math
import os
import threading

import numba
import numpy as np
from numba.np.ufunc import parallel as _numba_parallel
from numpy.typing import NDArray

from ._kernel_python import DEMAND as _DEMAND
from ._kernel_python import FRICTION as _FRICTION
from ._kernel_python import POSITION as _POSITION
from ._kernel_python import fraction as _python_fraction
from ._kernel_python import step as _python_step

__all__ = ["fault_fraction_compiled", "step_compiled"]


# the per-sample pieces are the plain-Python kernel's own functions, compiled: one source
_step = numba.njit(cache=True, inline="always")(_python_step)
_fraction = numba.njit(cache=True, inline="always")(_python_fraction)

#: The per-sample pieces, for compiled code that puts the valve inside a loop.
step_compiled = _step
fault_fraction_compiled = _fraction


@numba.njit(cache=True, nogil=True)
def _simulate_valve(
    i: int,
    u: NDArray[np.float64],
    y0: NDArray[np.float64],
    ts: NDArray[np.float64],
    tc: NDArray[np.float64],
    f0: NDArray[np.float64],
    amount: NDArray[np.float64],
    start: NDArray[np.int64],
    ramp: NDArray[np.int64],
    dt: float,
    out: NDArray[np.float64],
) -> bool:
    """Valve ``i`` of the batch into ``out[i]``; False if its input has a NaN or infinity.

    ``amount``, ``start``, ``ramp``: shape (n_valves, n_channels), channels as in
    ``PAPER_CHANNELS``; each channel's amount is scaled by its ramp fraction per sample.
    """
    n = u.shape[1]
    tsi = ts[i]
    tci = tc[i]
    decay = math.exp(-dt / tci)
    y = y0[i]
    df, fs, fr = amount[i, _FRICTION], start[i, _FRICTION], ramp[i, _FRICTION]
    oi, os_, or_ = amount[i, _DEMAND], start[i, _DEMAND], ramp[i, _DEMAND]
    bi, bs, br = amount[i, _POSITION], start[i, _POSITION], ramp[i, _POSITION]
    plain = df == 0.0 and oi == 0.0 and bi == 0.0
    f = f0[i]
    check = 0.0  # stays 0 while every input is finite (d - d is NaN for NaN and inf)
    for k in range(n):
        out[i, k] = y if plain else y + bi * _fraction(k, bs, br)
        d = u[i, k]
        check += d - d
        if k == n - 1:
            break
        if not plain:
            f = f0[i] + df * _fraction(k, fs, fr)
            d += oi * _fraction(k, os_, or_)
        y = _step(y, d, tsi, tci, f, dt, decay)
    return check == 0.0


@numba.njit(cache=True, nogil=True)
def _simulate_kernel(
    u: NDArray[np.float64],
    y0: NDArray[np.float64],
    ts: NDArray[np.float64],
    tc: NDArray[np.float64],
    f0: NDArray[np.float64],
    amount: NDArray[np.float64],
    start: NDArray[np.int64],
    ramp: NDArray[np.int64],
    dt: float,
    out: NDArray[np.float64],
    finite: NDArray[np.bool_],
) -> None:
    """Every valve of the batch, one after the other (``finite[i]``: valve i's input is)."""
    for i in range(u.shape[0]):
        finite[i] = _simulate_valve(i, u, y0, ts, tc, f0, amount, start, ramp, dt, out)


@numba.njit(cache=True, nogil=True, parallel=True)
def _simulate_kernel_parallel(
    u: NDArray[np.float64],
    y0: NDArray[np.float64],
    ts: NDArray[np.float64],
    tc: NDArray[np.float64],
    f0: NDArray[np.float64],
    amount: NDArray[np.float64],
    start: NDArray[np.int64],
    ramp: NDArray[np.int64],
    dt: float,
    out: NDArray[np.float64],
    finite: NDArray[np.bool_],
) -> None:
    """As :func:`_simulate_kernel`, the valves shared among numba's threads.

    The valves are independent and each is computed by the same code, so the result is
    bit-identical to the serial kernel's whatever the number of threads.
    """
    for i in numba.prange(u.shape[0]):
        finite[i] = _simulate_valve(i, u, y0, ts, tc, f0, amount, start, ramp, dt, out)


# The parallel kernel is used for batches of at least this many valve-samples (below it,
# starting the threads costs more than they save), by one caller at a time (not every numba
# threading layer accepts concurrent launches), and not in a process forked from one whose
# numba threads were running (GNU OpenMP aborts such a child when it starts a parallel region).
_PARALLEL_MIN_SAMPLES = 200_000
_PARALLEL_LOCK = threading.Lock()
_forked_with_threads = False


def _numba_threads_started() -> bool:
    return bool(getattr(_numba_parallel, "_is_initialized", True))


def _after_fork_in_child() -> None:
    global _forked_with_threads
    _forked_with_threads = _forked_with_threads or _numba_threads_started()


os.register_at_fork(after_in_child=_after_fork_in_child)


def _run_kernel(
    u: NDArray[np.float64],
    y0: NDArray[np.float64],
    ts: NDArray[np.float64],
    tc: NDArray[np.float64],
    f0: NDArray[np.float64],
    channels: tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]],
    dt: float,
    out: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Run the serial or the parallel kernel; returns which valves had a finite input."""
    nv, n = u.shape
    finite = np.empty(nv, np.bool_)
    amount, start, ramp = channels
    if (
        nv > 1
        and nv * n >= _PARALLEL_MIN_SAMPLES
        and not _forked_with_threads
        and numba.get_num_threads() > 1
        and _PARALLEL_LOCK.acquire(blocking=False)
    ):
        # valves handed out in chunks, a few per thread, so that a thread slowed by other
        # work on a shared machine takes fewer of them
        old = numba.set_parallel_chunksize(max(1, nv // (8 * numba.get_num_threads())))
        try:
            _simulate_kernel_parallel(u, y0, ts, tc, f0, amount, start, ramp, dt, out, finite)
        finally:
            numba.set_parallel_chunksize(old)
            _PARALLEL_LOCK.release()
    else:
        _simulate_kernel(u, y0, ts, tc, f0, amount, start, ramp, dt, out, finite)
    return finite
