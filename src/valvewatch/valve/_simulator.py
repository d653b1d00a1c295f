"""The paper's valve simulator: :func:`simulate` (one valve or a batch) and :func:`step`.

The per-sample closed-form solution and its numba kernels are in ``_kernel.py``, the same
kernel in plain Python for a process's first short simulations in ``_kernel_python.py``;
this module checks the arguments, encodes the faults from the fault table, chooses the
kernel (:func:`_run`) and adds the measurement (noise, ADC).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from .._rng import RngLike, as_generator
from .._validation import Interval, check, require
from ._faults import FaultSpec, fault_kind
from ._kernel_python import DEMAND as _DEMAND
from ._kernel_python import run_python
from ._kernel_python import step as _step
from ._paper_faults import PAPER_CHANNELS, PAPER_MODEL
from ._params import ValveParams

__all__ = ["quantise", "simulate", "step"]

#: Valve-samples that a process simulates in Python (``_kernel_python.py``) while numba's
#: compiled kernel is not loaded: importing numba and loading the kernel costs about 1 CPU-s
#: in a fresh process, the Python loop about 0.2 us a sample. A process that simulates more
#: loads the kernel, once; the numbers are the same either way.
PYTHON_RUN_LIMIT = 2_000_000
_python_samples = 0  # valve-samples simulated in Python so far in this process
_loaded = False


def _kernel_loaded() -> bool:
    """Whether this process has loaded the compiled kernel already."""
    global _loaded
    if not _loaded:
        kernel = sys.modules.get(f"{__package__}._kernel")
        _loaded = kernel is not None and bool(kernel._simulate_kernel.signatures)
    return _loaded


def _run(
    u: NDArray[np.float64],
    y0: NDArray[np.float64],
    ts: NDArray[np.float64],
    tc: NDArray[np.float64],
    f0: NDArray[np.float64],
    channels: tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]],
    dt: float,
    out: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Every valve of the batch into ``out``, in Python or compiled (see
    ``PYTHON_RUN_LIMIT``); returns which valves had a finite input."""
    global _python_samples
    if _python_samples + u.size <= PYTHON_RUN_LIMIT and not _kernel_loaded():
        _python_samples += u.size
        return run_python(u, y0, ts, tc, f0, channels, dt, out)
    from ._kernel import _run_kernel

    return _run_kernel(u, y0, ts, tc, f0, channels, dt, out)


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


_POSITIVE = Interval(float, 0, None, "neither")
_NON_NEGATIVE = Interval(float, 0, None)


def _check_dt(dt: float) -> None:
    require(_POSITIVE.holds(dt), "dt", "a positive number of seconds", dt)


def _per_valve_params(params: ValveParams | Sequence[ValveParams], nv: int) -> list[ValveParams]:
    if isinstance(params, ValveParams):
        return [params] * nv
    plist = list(params)
    ok = len(plist) == nv and all(isinstance(p, ValveParams) for p in plist)
    require(
        ok,
        "params",
        f"one ValveParams or one per valve ({nv})",
        params,
        shown=f"{len(plist)} items",
    )
    return plist


def _per_valve_faults(
    faults: Sequence[FaultSpec] | Sequence[Sequence[FaultSpec]], nv: int
) -> list[tuple[FaultSpec, ...]]:
    flist = list(faults)
    if not flist or all(isinstance(f, FaultSpec) for f in flist):
        return [tuple(flist)] * nv  # type: ignore[arg-type]
    expected = f"a list of FaultSpec for every valve, or one list per valve ({nv})"
    require(len(flist) == nv, "faults", expected, faults, shown=f"{len(flist)} lists")
    out = []
    for item in flist:
        group: tuple[FaultSpec, ...] = tuple(item)  # type: ignore[arg-type]
        bad = [type(f).__name__ for f in group if not isinstance(f, FaultSpec)]
        require(
            not bad,
            "faults",
            "FaultSpec values",
            faults,
            shown=f"a {bad[0] if bad else ''}",
        )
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
        require(
            len(set(kinds)) == len(kinds),
            "faults",
            "no two faults of the same kind on one valve",
            faults,
            shown=f"valve {i} with the kinds {kinds}",
        )
        used: dict[str, str] = {}
        for fault in group:
            try:
                entry = fault_kind(fault.kind, PAPER_MODEL)
            except ParameterError as exc:
                raise ParameterError(
                    parameter="faults",
                    expected=f"faults of the paper's valve ({exc})",
                    given=faults,
                    owner="simulate",
                    shown=repr(fault.kind),
                ) from None
            if entry.channel in used:
                both = f"{used[entry.channel]!r} and {fault.kind!r}"
                raise ParameterError(
                    parameter="faults",
                    expected="at most one fault on each channel of a valve",
                    given=faults,
                    shown=f"valve {i} with {both} on the {entry.channel!r} channel",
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
    check(None, "adc_bits", bits, Interval(int, 1, 32))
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
    ok = out.shape == np.shape(y) and out.dtype == np.float64
    require(
        ok,
        "out",
        f"a float64 array of shape {np.shape(y)}",
        out,
        shown=f"{out.dtype} of shape {out.shape}",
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
    require(
        isinstance(out, np.ndarray),
        "out",
        "a numpy array",
        out,
        shown=type(out).__name__,
    )
    assert isinstance(out, np.ndarray)
    wrong = []
    if out.shape != shape:
        wrong.append(f"shape {out.shape}")
    if out.dtype != np.float64:
        wrong.append(f"dtype {out.dtype}")
    if not out.flags.c_contiguous:
        wrong.append("not C-contiguous")
    if not out.flags.writeable:
        wrong.append("not writeable")
    expected = f"a C-contiguous, writeable float64 array of shape {shape} (the shape of 'u')"
    require(not wrong, "out", expected, out, shown="an array of " + ", ".join(wrong))
    require(
        not np.may_share_memory(out, u),
        "out",
        "an array that does not share memory with 'u'",
        out,
        shown="one that does",
    )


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
    same, bit for bit, on any number of threads. A process's first short simulations run in
    Python instead of loading numba (``PYTHON_RUN_LIMIT``), with the same numbers.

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
    ok = arr.ndim in (1, 2) and arr.shape[-1] > 0
    require(
        ok,
        "u",
        "an array of shape (n_samples,) or (n_valves, n_samples) with at least one sample",
        u,
        shown=f"shape {arr.shape}",
    )
    require(_NON_NEGATIVE.holds(noise_std), "noise_std", "a non-negative number", noise_std)
    if adc_bits is not None:
        _check_adc_bits(adc_bits)
    if out is not None:
        _check_out(out, arr.shape, arr)
    ok = Interval(int, 0, None).holds(first_sample)
    require(ok, "first_sample", "a non-negative integer", first_sample)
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
        require(bool(np.all((y0a >= 0) & (y0a <= 1))), "y0", "a position in 0..1", y0)

    y = np.empty_like(u2) if out is None else out.reshape(u2.shape)
    finite = _run(u2, y0a, ts, tc, f0, (amount, start, ramp), float(dt), y)
    n_bad = int(np.count_nonzero(~finite))
    require(
        n_bad == 0,
        "u",
        "finite numbers",
        u,
        shown=f"NaN or infinite values in {n_bad} valve{'s' if n_bad > 1 else ''}",
    )
    if noise_std > 0:
        _add_noise(y, float(noise_std), as_generator(rng))
    if adc_bits is not None:
        quantise(y, adc_bits, out=y)
    if out is not None:
        return out
    return y[0] if single else y
