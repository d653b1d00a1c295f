"""Exact per-sample solution of the paper's Appendix A valve.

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
from collections.abc import Sequence

import numba
import numpy as np
from numba.np.ufunc import parallel as _numba_parallel
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from .._rng import RngLike, as_generator
from ._faults import FaultSpec, fault_kind
from ._paper_faults import PAPER_CHANNELS, PAPER_MODEL
from ._params import ValveParams

__all__ = ["quantise", "simulate", "step"]

_FRICTION = PAPER_CHANNELS.index("friction")
_DEMAND = PAPER_CHANNELS.index("demand")
_POSITION = PAPER_CHANNELS.index("position")


@numba.njit(cache=True, inline="always")
def _step(y: float, d: float, ts: float, tc: float, f: float, dt: float, decay: float) -> float:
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


@numba.njit(cache=True, inline="always")
def _fraction(k: int, start: int, ramp: int) -> float:
    if k < start:
        return 0.0
    if ramp <= 0:
        return 1.0
    fr = (k - start + 1) / ramp
    return 1.0 if fr > 1.0 else fr


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True, parallel=True)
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
# numba threads were running (a forked copy of a GNU OpenMP thread pool can hang).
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


def step(
    position: float, demand: float, params: ValveParams = ValveParams(), dt: float = 0.1
) -> float:
    """Advance the valve by one sample of length ``dt`` under a held demand.

    Parameters
    ----------
    position : float
        Stem position at the start of the sample, fraction of stroke 0..1.
    demand : float
        Demanded position (normalised input), held over the sample.
    params : ValveParams
        The valve.
    dt : float
        Sample time, s.

    Returns
    -------
    float
        Stem position at the end of the sample, clipped to 0..1.

    Examples
    --------
    >>> round(step(0.5, 0.52), 6)  # error 0.02 is inside the 5 % friction band
    0.5
    """
    _check_dt(dt)
    p = params
    return float(
        _step(
            float(position),
            float(demand),
            p.stroke_time_s,
            p.time_constant_s,
            p.friction,
            float(dt),
            math.exp(-dt / p.time_constant_s),
        )
    )


def _check_dt(dt: float) -> None:
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ParameterError(
            f"The 'dt' parameter must be a positive number of seconds. Got {dt!r}."
        )


def _per_valve_params(params: ValveParams | Sequence[ValveParams], nv: int) -> list[ValveParams]:
    if isinstance(params, ValveParams):
        return [params] * nv
    plist = list(params)
    if len(plist) != nv or not all(isinstance(p, ValveParams) for p in plist):
        raise ParameterError(
            f"The 'params' argument must be one ValveParams or one per valve ({nv}). "
            f"Got {len(plist)} items."
        )
    return plist


def _per_valve_faults(
    faults: Sequence[FaultSpec] | Sequence[Sequence[FaultSpec]], nv: int
) -> list[tuple[FaultSpec, ...]]:
    flist = list(faults)
    if not flist or all(isinstance(f, FaultSpec) for f in flist):
        return [tuple(flist)] * nv  # type: ignore[arg-type]
    if len(flist) != nv:
        raise ParameterError(
            "The 'faults' argument must be a list of FaultSpec for every valve, or one list "
            f"per valve ({nv}). Got {len(flist)} lists."
        )
    out = []
    for item in flist:
        group: tuple[FaultSpec, ...] = tuple(item)  # type: ignore[arg-type]
        if not all(isinstance(f, FaultSpec) for f in group):
            raise ParameterError("Every fault must be a FaultSpec.")
        out.append(group)
    return out


def _encode_faults(
    faults: list[tuple[FaultSpec, ...]], params: list[ValveParams]
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Per valve and channel: the full-size amount, the first sample and the ramp length."""
    shape = (len(faults), len(PAPER_CHANNELS))
    amount, start, ramp = np.zeros(shape), np.zeros(shape, np.int64), np.zeros(shape, np.int64)
    for i, group in enumerate(faults):
        kinds = [f.kind for f in group]
        if len(set(kinds)) != len(kinds):
            raise ParameterError(f"Valve {i} has more than one fault of the same kind: {kinds}.")
        used: dict[str, str] = {}
        for fault in group:
            try:
                entry = fault_kind(fault.kind, PAPER_MODEL)
            except ParameterError as exc:
                raise ParameterError(f"The 'faults' argument of simulate(): {exc}.") from None
            if entry.channel in used:
                raise ParameterError(
                    f"Valve {i}: the faults {used[entry.channel]!r} and {fault.kind!r} both act "
                    f"on the {entry.channel!r} channel; give at most one of them."
                )
            used[entry.channel] = fault.kind
            c = PAPER_CHANNELS.index(entry.channel)
            amount[i, c] = entry.amount(fault.value, params[i])
            start[i, c], ramp[i, c] = fault.start_sample, fault.ramp_samples
    return amount, start, ramp


def _first_fraction(
    start: NDArray[np.int64], ramp: NDArray[np.int64], channel: int
) -> NDArray[np.float64]:
    """The kernel's ramp fraction at sample 0 of one channel, per valve (``_fraction(0, ...)``)."""
    s, r = start[:, channel], ramp[:, channel]
    return np.where(s > 0, 0.0, np.where(r > 0, np.minimum(1.0, 1.0 / np.maximum(r, 1)), 1.0))


def _check_adc_bits(bits: int) -> int:
    if not (isinstance(bits, int) and not isinstance(bits, bool) and 1 <= bits <= 32):
        raise ParameterError(f"The 'adc_bits' parameter must be an integer 1..32. Got {bits!r}.")
    return 2**bits - 1


def quantise(
    y: NDArray[np.float64], bits: int, *, out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Quantise positions in 0..1 to an ADC of ``bits`` bits (``2**bits - 1`` steps).

    Readings outside 0..1 are clipped to the ADC's range. With ``out`` (of the shape of
    ``y``, float64; ``y`` itself allowed) the result is written there and returned.

    Examples
    --------
    >>> quantise(np.array([-0.1, 0.5, 0.52, 1.2]), 2)  # levels 0, 1/3, 2/3, 1
    array([0.        , 0.66666667, 0.66666667, 1.        ])
    """
    levels = _check_adc_bits(bits)
    if out is None:
        return np.round(np.clip(y, 0.0, 1.0) * levels) / levels
    np.clip(y, 0.0, 1.0, out=out)
    out *= levels
    np.round(out, out=out)
    out /= levels
    return out


_NOISE_CHUNK = 1 << 16  # samples of measurement noise drawn at a time


def _add_noise(out: NDArray[np.float64], std: float, g: np.random.Generator) -> None:
    """``out += g.normal(0, std, out.shape)``, drawn in chunks instead of one big array.

    ``normal(0, s)`` is ``0 + s * standard_normal()`` draw for draw, so the values equal
    the one-array expression bit for bit.
    """
    flat = out.reshape(-1)  # a view: out is C-contiguous
    buf = np.empty(min(flat.size, _NOISE_CHUNK))
    for lo in range(0, flat.size, buf.size):
        chunk = buf[: min(buf.size, flat.size - lo)]
        g.standard_normal(out=chunk)
        chunk *= std
        flat[lo : lo + chunk.size] += chunk


def _check_out(out: object, shape: tuple[int, ...], u: NDArray[np.float64]) -> None:
    if not isinstance(out, np.ndarray):
        raise ParameterError(f"The 'out' argument must be a numpy array. Got {type(out).__name__}.")
    problems = []
    if out.shape != shape:
        problems.append(f"shape {shape} (the shape of 'u'), not {out.shape}")
    if out.dtype != np.float64:
        problems.append(f"dtype float64, not {out.dtype}")
    if not out.flags.c_contiguous:
        problems.append("C-contiguous")
    if not out.flags.writeable:
        problems.append("writeable")
    if problems:
        raise ParameterError(f"The 'out' argument must be {', '.join(problems)}.")
    if np.may_share_memory(out, u):
        raise ParameterError("The 'out' argument must not share memory with 'u'.")


def simulate(
    u: ArrayLike,
    params: ValveParams | Sequence[ValveParams] = ValveParams(),
    *,
    dt: float = 0.1,
    faults: Sequence[FaultSpec] | Sequence[Sequence[FaultSpec]] = (),
    y0: float | ArrayLike | None = None,
    noise_std: float = 0.0,
    adc_bits: int | None = None,
    rng: RngLike = None,
    out: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Simulate the stem position of one valve or a batch of valves.

    A batch is shared among numba's threads (``numba.set_num_threads``, or the
    ``NUMBA_NUM_THREADS`` environment variable) when it is large enough; the result is the
    same, bit for bit, on any number of threads.

    Parameters
    ----------
    u : array_like of shape (n_samples,) or (n_valves, n_samples)
        Valve input normalised 0..1 over the input pressure range (the demanded
        position); ``u[k]`` is held over ``[t_k, t_k+1)``.
    params : ValveParams or sequence of ValveParams
        One valve for all, or one per valve.
    dt : float
        Sample time, s.
    faults : sequence of FaultSpec, or one sequence per valve
        Faults to inject, kinds of the paper's valve (``fault_kinds('paper')``); at most
        one of each kind, and one per simulation channel, per valve.
    y0 : float or array_like of shape (n_valves,), optional
        Initial stem position. By default the valve starts at rest where its first
        effective demand puts it: ``u[0]`` plus the part of any input offset acting at
        sample 0 (all of an abrupt one, ``1 / ramp_samples`` of a ramped one), clipped to
        0..1. A sensor fault shifts the reading, not this position.
    noise_std : float
        Standard deviation of Gaussian measurement noise added to the returned
        position (fraction of stroke). The valve itself moves noise-free.
    adc_bits : int, optional
        Quantise the measured position to this many bits.
    rng : numpy.random.Generator, int or None
        Source of the measurement noise.
    out : ndarray of the shape of ``u``, optional
        Write the result here (float64, C-contiguous, writeable, not overlapping ``u``)
        instead of into a new array; for long batches this saves allocating and first
        touching the output. Checked before any work; if the simulation then fails (a NaN
        in ``u``) its content is unspecified.

    Returns
    -------
    ndarray of the shape of ``u``
        Measured stem position, fraction of stroke; ``y[k]`` is at ``t_k``. ``out`` when
        given.

    Examples
    --------
    >>> import numpy as np
    >>> y = simulate(np.full(100, 0.8), y0=0.2)
    >>> round(float(y[-1]), 4)  # settles F = 0.05 short of the demand
    0.75
    """
    _check_dt(dt)
    arr = np.asarray(u, dtype=np.float64)
    if arr.ndim not in (1, 2) or arr.shape[-1] == 0:
        raise ParameterError(
            f"The 'u' argument must have shape (n_samples,) or (n_valves, n_samples) with at "
            f"least one sample. Got shape {arr.shape}."
        )
    if not (isinstance(noise_std, int | float) and math.isfinite(noise_std) and noise_std >= 0):
        raise ParameterError(
            f"The 'noise_std' parameter must be a non-negative number. Got {noise_std!r}."
        )
    if adc_bits is not None:
        _check_adc_bits(adc_bits)
    if out is not None:
        _check_out(out, arr.shape, arr)
    single = arr.ndim == 1
    u2 = np.ascontiguousarray(arr.reshape(1, -1) if single else arr)
    nv = u2.shape[0]
    plist = _per_valve_params(params, nv)
    fl = _per_valve_faults(faults, nv)

    ts = np.array([p.stroke_time_s for p in plist])
    tc = np.array([p.time_constant_s for p in plist])
    f0 = np.array([p.friction for p in plist])
    amount, start, ramp = _encode_faults(fl, plist)
    if y0 is None:
        y0a = np.clip(u2[:, 0] + amount[:, _DEMAND] * _first_fraction(start, ramp, _DEMAND), 0, 1)
    else:
        y0a = np.broadcast_to(np.asarray(y0, dtype=np.float64), (nv,)).copy()
        if not np.all((y0a >= 0) & (y0a <= 1)):
            raise ParameterError(f"The 'y0' parameter must lie in 0..1. Got {y0!r}.")

    y = np.empty_like(u2) if out is None else out.reshape(u2.shape)
    finite = _run_kernel(u2, y0a, ts, tc, f0, (amount, start, ramp), float(dt), y)
    if not finite.all():
        raise ParameterError("The 'u' argument contains NaN or infinite values.")
    if noise_std > 0:
        _add_noise(y, float(noise_std), as_generator(rng))
    if adc_bits is not None:
        quantise(y, adc_bits, out=y)
    if out is not None:
        return out
    return y[0] if single else y
