"""The paper's valve simulator: :func:`simulate` (one valve or a batch) and :func:`step`.

The per-sample closed-form solution and its numba kernels are in ``_kernel.py``; this
module checks the arguments, encodes the faults from the fault table, and adds the
measurement (noise, ADC).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from .._rng import RngLike, as_generator
from ._faults import FaultSpec, fault_kind
from ._kernel import _DEMAND, _run_kernel, _step
from ._paper_faults import PAPER_CHANNELS, PAPER_MODEL
from ._params import ValveParams

__all__ = ["quantise", "simulate", "step"]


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
    grown = np.minimum(1.0, (1 - s) / np.maximum(r, 1))  # a start before u[0] has grown more
    return np.where(s > 0, 0.0, np.where(r > 0, grown, 1.0))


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
    if out.shape != np.shape(y) or out.dtype != np.float64:
        raise ParameterError(
            f"The 'out' argument must be a float64 array of shape {np.shape(y)}. "
            f"Got {out.dtype} of shape {out.shape}."
        )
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
    first_sample: int = 0,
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

    Other Parameters
    ----------------
    first_sample : int
        Index of ``u[0]`` in a longer record, on whose sample numbers the faults' start
        and ramp are counted (default 0). With ``y0`` set to the last position of the
        previous block, a record simulated block by block equals the whole record
        simulated at once (noise aside).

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
    ok = isinstance(first_sample, int | np.integer) and not isinstance(first_sample, bool)
    if not (ok and first_sample >= 0):
        raise ParameterError(
            f"The 'first_sample' parameter must be a non-negative integer. Got {first_sample!r}."
        )
    single = arr.ndim == 1
    u2 = np.ascontiguousarray(arr.reshape(1, -1) if single else arr)
    nv = u2.shape[0]
    plist = _per_valve_params(params, nv)
    fl = _per_valve_faults(faults, nv)

    ts = np.array([p.stroke_time_s for p in plist])
    tc = np.array([p.time_constant_s for p in plist])
    f0 = np.array([p.friction for p in plist])
    amount, start, ramp = _encode_faults(fl, plist)
    start -= int(first_sample)  # the kernel counts from u[0]; a fault may have begun before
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
