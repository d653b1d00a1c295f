"""The kernel of ``_kernel.py`` in plain Python, for the first short simulations of a process.

Importing numba and loading the compiled kernel from its cache costs about 1 CPU-s in a
fresh process (numba's start-up imports scipy.linalg); the loop below runs a sample in
about 0.2 us. :func:`valvewatch.valve.simulate` therefore runs here until a process has
simulated ``PYTHON_RUN_LIMIT`` valve-samples (a ``detect`` on a short record never loads
numba), and on the compiled kernel after that, or at once if it is loaded already.

Every operation is the compiled kernel's, in its order, on the same float64 values
(``math.exp`` is the C library's ``exp`` in both; numba does not contract or reorder
floating-point operations without ``fastmath``): the two give the same numbers bit for
bit, which the tests check on random valves, inputs and faults.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._paper_faults import PAPER_CHANNELS

__all__ = ["DEMAND", "FRICTION", "POSITION", "fraction", "run_python", "step"]

FRICTION = PAPER_CHANNELS.index("friction")
DEMAND = PAPER_CHANNELS.index("demand")
POSITION = PAPER_CHANNELS.index("position")


def step(y: float, d: float, ts: float, tc: float, f: float, dt: float, decay: float) -> float:
    """One sample of the valve (compiled, ``_kernel._step``)."""
    e = d - y
    s = 1.0 if e > 0.0 else -1.0
    a = abs(e) - f
    if a <= 0.0:
        return y
    thr = tc / ts
    if a > thr:
        t1 = (a - thr) * ts  # time to slow down to the first-order region
        if t1 >= dt:
            yn = y + s * dt / ts
        else:
            yn = y + s * (a - thr * math.exp(-(dt - t1) / tc))
    else:
        yn = y + s * a * (1.0 - decay)
    if yn < 0.0:
        return 0.0
    if yn > 1.0:
        return 1.0
    return yn


def fraction(k: int, start: int, ramp: int) -> float:
    """A fault's ramp fraction at sample ``k`` (compiled, ``_kernel._fraction``)."""
    if k < start:
        return 0.0
    if ramp <= 0:
        return 1.0
    fr = (k - start + 1) / ramp
    return 1.0 if fr > 1.0 else fr


def _plain(u: list[float], y: float, ts: float, tc: float, f: float, dt: float) -> list[float]:
    """A valve without faults: ``step`` written out in the loop (a call per sample would
    double the time), one branch per direction of motion. The sign ``s`` multiplies
    exactly, so ``y + s * w`` is ``y + w`` or ``y - w`` and ``s * dt / ts`` is ``+-(dt / ts)``;
    ``abs(e)`` is ``e`` or ``-e`` (at ``e = 0`` the stem stays either way)."""
    decay = math.exp(-dt / tc)
    thr = tc / ts
    v = dt / ts
    one_m = 1.0 - decay
    exp = math.exp
    out = [0.0] * len(u)
    for k in range(len(u) - 1):
        out[k] = y
        e = u[k] - y
        if e > 0.0:
            a = e - f
            if a <= 0.0:
                continue
            if a > thr:
                t1 = (a - thr) * ts
                y = y + v if t1 >= dt else y + (a - thr * exp(-(dt - t1) / tc))
            else:
                y = y + a * one_m
            if y > 1.0:
                y = 1.0
        else:
            a = -e - f
            if a <= 0.0:
                continue
            if a > thr:
                t1 = (a - thr) * ts
                y = y - v if t1 >= dt else y - (a - thr * exp(-(dt - t1) / tc))
            else:
                y = y - a * one_m
            if y < 0.0:
                y = 0.0
    out[-1] = y
    return out


def _faulty(
    u: list[float], y: float, ts: float, tc: float, f0: float, channels: list[list[float]],
    dt: float,
) -> list[float]:  # fmt: skip
    """A valve with faults: ``channels`` holds (amount, start, ramp) per channel."""
    (df, fs, fr), (oi, os_, or_), (bi, bs, br) = (
        (float(a), int(s), int(r)) for a, s, r in channels
    )
    decay = math.exp(-dt / tc)
    n = len(u)
    out = [0.0] * n
    for k in range(n):
        out[k] = y + bi * fraction(k, bs, br)
        if k == n - 1:
            break
        f = f0 + df * fraction(k, fs, fr)
        d = u[k] + oi * fraction(k, os_, or_)
        y = step(y, d, ts, tc, f, dt, decay)
    return out


def run_python(
    u: NDArray[np.float64],
    y0: NDArray[np.float64],
    ts: NDArray[np.float64],
    tc: NDArray[np.float64],
    f0: NDArray[np.float64],
    channels: tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]],
    dt: float,
    out: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """``_kernel._run_kernel`` in Python: every valve into ``out``; which had a finite input."""
    amount, start, ramp = channels
    for i in range(u.shape[0]):
        ui = u[i].tolist()
        if amount[i, FRICTION] == 0.0 and amount[i, DEMAND] == 0.0 and amount[i, POSITION] == 0.0:
            out[i] = _plain(ui, float(y0[i]), float(ts[i]), float(tc[i]), float(f0[i]), dt)
        else:
            ch = [[amount[i, c], start[i, c], ramp[i, c]] for c in (FRICTION, DEMAND, POSITION)]
            out[i] = _faulty(ui, float(y0[i]), float(ts[i]), float(tc[i]), float(f0[i]), ch, dt)
    return np.asarray(np.isfinite(u).all(axis=1))
