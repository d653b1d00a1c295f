"""The valve slot of the loop: any actuator model given as a per-sample step function.

An :class:`Actuator` is a compiled (numba) step function and a ``prepare`` function:

* ``prepare(u0, dt) -> (params, state)``: float64 vectors of the model's parameters for the
  simulation step ``dt`` and of its state at rest under the first input ``u0`` (normalised
  0..1, the controller output / 100);
* ``step(state, params, u, k, dt) -> (position, measured, position_end)``: the stem position
  at ``t_k`` (fraction of stroke), what its transmitter reads then, and the position at the
  end of the sample, after advancing ``state`` over ``[t_k, t_k+1)`` under the input ``u``
  held (``k`` counts samples from 0, for faults that start or ramp at a sample).

The loop's compiled kernel calls ``step`` once per sample between the controller and the
process. The built-in models have their kernel compiled once and cached on disk
(:func:`paper_valve`, :func:`damadics_valve`); any other step function plugs in as it is
and is compiled in each process that uses it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ..valve import (
    PAPER_MODEL,
    FaultSpec,
    ValveParams,
    fault_fraction_compiled,
    fault_kind,
    step_compiled,
)
from ..valve.damadics import (
    DAMADICS_FAULTS,
    N_OUT,
    O_X,
    O_XM,
    S_XPREV,
    ActuatorFault,
    ActuatorParams,
    advance_compiled,
    get_actuator,
    initial_state,
    pack_params,
)

__all__ = ["Actuator", "damadics_valve", "paper_valve"]

Array = NDArray[np.float64]
Prepare = Callable[[float, float], tuple[Array, Array]]


@dataclass(frozen=True, eq=False)
class Actuator:
    """An actuator model in the loop's valve slot (see the module notes).

    Parameters
    ----------
    name : str
        The model's name (``'paper'``, ``'damadics'``, or any other).
    step : numba dispatcher
        ``step(state, params, u, k, dt) -> (position, measured, position_end)``.
    prepare : callable
        ``prepare(u0, dt) -> (params, state)``.
    label : str
        One line describing the valve and its faults.
    input_range_kpa : (float, float)
        The actuator pressure that inputs 0 and 1 stand for (the ``pressure_kpa`` column).
    """

    name: str
    step: Any
    prepare: Prepare
    label: str
    input_range_kpa: tuple[float, float] = (20.0, 100.0)

    def pressure_kpa(self, op_pct: Array) -> Array:
        """The actuator pressure of the controller output ``op_pct`` (%), kPa."""
        lo, hi = self.input_range_kpa
        return lo + (hi - lo) * (np.asarray(op_pct, dtype=np.float64) / 100.0)


# --- the paper's valve -------------------------------------------------------------------------

# parameters: Ts, Tc, F0, then (amount, start, ramp) of the friction, demand and position
# channels (valve.simulate's fault encoding, counted in samples of the loop)
_TS, _TC, _F0 = 0, 1, 2
_CH = 3


@numba.njit(cache=True)
def paper_step(state: Array, prm: Array, u: float, k: int, dt: float) -> tuple[float, float, float]:
    """One sample of the paper's valve with its faults, as :func:`valve.simulate` does it."""
    y = state[0]
    ts, tc, f0 = prm[_TS], prm[_TC], prm[_F0]
    df, fs, fr = prm[_CH], int(prm[_CH + 1]), int(prm[_CH + 2])
    oi, os_, or_ = prm[_CH + 3], int(prm[_CH + 4]), int(prm[_CH + 5])
    bi, bs, br = prm[_CH + 6], int(prm[_CH + 7]), int(prm[_CH + 8])
    plain = df == 0.0 and oi == 0.0 and bi == 0.0
    meas = y if plain else y + bi * fault_fraction_compiled(k, bs, br)
    f = f0
    d = u
    if not plain:
        f = f0 + df * fault_fraction_compiled(k, fs, fr)
        d = u + oi * fault_fraction_compiled(k, os_, or_)
    state[0] = step_compiled(y, d, ts, tc, f, dt, math.exp(-dt / tc))
    return y, meas, state[0]


def _paper_channels(faults: Sequence[FaultSpec], params: ValveParams) -> Array:
    """(amount, start, ramp) of the friction, demand and position channels, flat."""
    out = np.zeros(9)
    used: dict[str, str] = {}
    for f in faults:
        if not isinstance(f, FaultSpec):
            raise ParameterError(f"Every fault must be a FaultSpec. Got {f!r}.")
        entry = fault_kind(f.kind, PAPER_MODEL)
        if entry.channel in used:
            raise ParameterError(
                f"The faults {used[entry.channel]!r} and {f.kind!r} both act on the "
                f"{entry.channel!r} channel; give at most one of them."
            )
        used[entry.channel] = f.kind
        c = 3 * ("friction", "demand", "position").index(entry.channel)
        out[c : c + 3] = (entry.amount(f.value, params), f.start_sample, f.ramp_samples)
    return out


_HEALTHY = ValveParams()


def paper_valve(
    params: ValveParams = _HEALTHY,
    faults: Sequence[FaultSpec] = (),
    *,
    y0: float | None = None,
) -> Actuator:
    """The paper's valve (Appendix A, :func:`valvewatch.valve.simulate`) for the loop.

    Parameters
    ----------
    params : ValveParams
        The healthy valve.
    faults : sequence of FaultSpec
        Faults of the paper's valve, their start and ramp in samples of the loop's step.
    y0 : float, optional
        Initial stem position; by default ``valve.simulate``'s: at rest where the first
        input (plus any input offset acting at sample 0) puts it.
    """
    if not isinstance(params, ValveParams):
        raise ParameterError(f"The 'params' argument must be a ValveParams. Got {params!r}.")
    channels = _paper_channels(tuple(faults), params)
    if y0 is not None and not (isinstance(y0, int | float) and 0 <= y0 <= 1):
        raise ParameterError(f"The 'y0' parameter must lie in 0..1. Got {y0!r}.")

    def prepare(u0: float, dt: float) -> tuple[Array, Array]:
        prm = np.r_[params.stroke_time_s, params.time_constant_s, params.friction, channels]
        if y0 is None:
            oi, os_, or_ = channels[3], int(channels[4]), int(channels[5])
            start = min(max(u0 + oi * fault_fraction_compiled(0, os_, or_), 0.0), 1.0)
        else:
            start = float(y0)
        return prm, np.array([start])

    text = ", ".join(f.describe(params) for f in faults) or "healthy"
    label = (f"paper's valve: Ts {params.stroke_time_s:g} s, Tc {params.time_constant_s:g} s, "
             f"friction {100 * params.friction:g} %; {text}")  # fmt: skip
    return Actuator(PAPER_MODEL, paper_step, prepare, label,
                    (params.input_low_kpa, params.input_high_kpa))  # fmt: skip


# --- the DAMADICS actuator ---------------------------------------------------------------------

_NP = 21  # the DAMADICS parameter vector (pack_params)
_P1, _P2, _T1, _SUB = _NP, _NP + 1, _NP + 2, _NP + 3
_FV = _NP + 4  # then the fault values, starts, ramps and stops, _NF each
_NF = len(DAMADICS_FAULTS)  # the fault vector's length: the fault table's rows


@numba.njit(cache=True)
def damadics_step(
    state: Array, prm: Array, u: float, k: int, dt: float
) -> tuple[float, float, float]:
    """One output sample of the DAMADICS actuator (noise-free, inputs held)."""
    cv = np.full(2, u)
    p1 = np.full(2, prm[_P1])
    p2 = np.full(2, prm[_P2])
    t1 = np.full(2, prm[_T1])
    out = np.empty((N_OUT, 1))
    f = prm[_FV : _FV + 4 * _NF]
    advance_compiled(prm[:_NP], cv, p1, p2, t1, False, np.empty(0), f[:_NF], f[_NF:2 * _NF],
                     f[2 * _NF:3 * _NF], f[3 * _NF:], k * dt, dt, int(prm[_SUB]), state,
                     out)  # fmt: skip
    return out[O_X, 0], out[O_XM, 0], state[S_XPREV] / prm[0]


def _damadics_faults(faults: Sequence[ActuatorFault]) -> Array:
    val, start, ramp, stop = np.zeros(_NF), np.zeros(_NF), np.zeros(_NF), np.full(_NF, np.inf)
    kinds = []
    for fl in faults:
        if not isinstance(fl, ActuatorFault):
            raise ParameterError(f"Every DAMADICS fault must be an ActuatorFault. Got {fl!r}.")
        kinds.append(fl.kind)
        j = fl.index - 1
        val[j] = fl.effective_direction * fl.strength
        start[j], ramp[j], stop[j] = fl.start_s, fl.effective_ramp_s, fl.stop_s
    if len(set(kinds)) != len(kinds):
        raise ParameterError(f"More than one DAMADICS fault of the same kind: {kinds}.")
    return np.r_[val, start, ramp, stop]


def damadics_valve(
    actuator: str | ActuatorParams = "A3",
    faults: Sequence[ActuatorFault] = (),
    *,
    p1_pa: float = 3.5e6,
    p2_pa: float = 2.6e6,
    t1_degc: float = 43.0,
    internal_dt: float = 0.0025,
    settle_s: float = 300.0,
) -> Actuator:
    """The DAMADICS actuator (:func:`valvewatch.valve.damadics.simulate_actuator`) for the loop.

    The controller output drives CV (0..1; 1 closes the fail-open valve); the position is
    the stem's X (0 open, 1 closed) and the measured one X'. Inlet and outlet pressure and
    the temperature are held. Before ``t = 0`` the actuator settles for ``settle_s`` on the
    first input, as ``simulate_actuator`` does. Faults' times are in seconds.
    """
    act = get_actuator(actuator)
    fvec = _damadics_faults(tuple(faults))
    for name, v in (("p1_pa", p1_pa), ("p2_pa", p2_pa), ("t1_degc", t1_degc)):
        if not (isinstance(v, int | float) and math.isfinite(v)):
            raise ParameterError(f"The '{name}' parameter must be a finite number. Got {v!r}.")
    if not (isinstance(settle_s, int | float) and math.isfinite(settle_s) and settle_s >= 0):
        raise ParameterError(f"The 'settle_s' parameter must be >= 0 s. Got {settle_s!r}.")

    def prepare(u0: float, dt: float) -> tuple[Array, Array]:
        sub = round(dt / internal_dt)
        if sub < 1 or abs(sub * internal_dt - dt) > 1e-9 * dt:
            raise ParameterError(
                f"The loop's step dt ({dt:g} s) must be an integer multiple of the DAMADICS "
                f"internal step ({internal_dt:g} s)."
            )
        pr = pack_params(act)
        prm = np.r_[pr, p1_pa, p2_pa, t1_degc, float(sub), fvec]
        state = initial_state(act)
        n_settle = math.ceil(settle_s / dt)
        if n_settle:
            zero, never = np.zeros(_NF), np.full(_NF, np.inf)  # no faults while it settles
            c, q1, q2, q3 = (np.full(n_settle + 1, v) for v in (u0, p1_pa, p2_pa, t1_degc))
            scratch = np.empty((N_OUT, n_settle))
            advance_compiled(pr, c, q1, q2, q3, False, np.empty(0), zero, zero, zero, never,
                             -n_settle * dt, dt, sub, state, scratch)  # fmt: skip
        return prm, state

    text = ", ".join(f.describe() for f in faults) or "healthy"
    return Actuator("damadics", damadics_step, prepare, f"DAMADICS actuator {act.name}; {text}")
