"""The process the valve acts on: first order (one or two lags) or integrating, with dead time.

The process input ``v`` is the valve's position in % of stroke plus the load disturbance (in
the same %), delayed by the dead time (rounded to whole samples):

* ``first_order``: ``PV = bias + x``, ``x`` the output of one lag ``tau1`` (and a second
  ``tau2`` in series, when given) driven by ``K v``; a lag's input is held over each sample
  and its update is exact for that held input (``x <- a x + (1 - a) K v``, ``a = exp(-dt /
  tau)``; a lag of 0 s passes its input through).
* ``integrating`` (a level): ``dPV/dt = K (x - bias)``, ``x`` the input through the lag
  ``tau1`` (0: none), ``bias`` the input that balances the outflow; PV stays within
  ``pv_low..pv_high`` (an empty or full tank).

:data:`LOOP_TYPES` are the presets of the usual loop types (:func:`process_preset`), and
:func:`tuned_pi` gives a PI tuning for a process by the SIMC rules (Skogestad 2003).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError, check_param
from ._controller import PIDController

__all__ = ["LOOP_TYPES", "PROCESS_KINDS", "Process", "process_preset", "tuned_pi"]

PROCESS_KINDS = ("first_order", "integrating")

# Layout of the process's parameter vector and state.
P_KIND, P_GAIN, P_TAU1, P_TAU2, P_BIAS, P_DELAY, P_LOW, P_HIGH = range(8)
N_PPARAM = 8
PS_X1, PS_X2, PS_PV, PS_HEAD = range(4)
N_PSTATE = 4


def _finite(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class Process:
    """A process of a control loop, in % of its measurement range.

    Parameters
    ----------
    kind : {'first_order', 'integrating'}
        See the module notes.
    gain : float
        ``K``: % of PV per % of input (first order), or % of PV per second per % of input
        (integrating). Non-zero; negative for a process that falls when the valve opens.
    time_constant_s : float
        ``tau1``, s (>= 0).
    dead_time_s : float
        Dead time, s (>= 0), rounded to whole samples of the simulation step.
    second_time_constant_s : float
        ``tau2``, s (>= 0; first order only): a second lag in series.
    bias : float
        First order: PV at zero input, %. Integrating: the input that holds the level, %.
    pv_low, pv_high : float
        Limits of an integrating process's PV, % (an empty and a full tank).
    """

    kind: str = "first_order"
    gain: float = 1.0
    time_constant_s: float = 30.0
    dead_time_s: float = 2.0
    second_time_constant_s: float = 0.0
    bias: float = 0.0
    pv_low: float = 0.0
    pv_high: float = 100.0

    def __post_init__(self) -> None:
        o = "Process"
        check_param(o, "kind", self.kind in PROCESS_KINDS, f"one of {PROCESS_KINDS}", self.kind)
        check_param(o, "gain", _finite(self.gain) and self.gain != 0, "a non-zero number",
                    self.gain)  # fmt: skip
        for name in ("time_constant_s", "dead_time_s", "second_time_constant_s"):
            v = getattr(self, name)
            check_param(o, name, _finite(v) and v >= 0, "a non-negative number of seconds", v)
        check_param(o, "bias", _finite(self.bias), "a finite number, %", self.bias)
        check_param(o, "pv_low", _finite(self.pv_low), "a finite number, %", self.pv_low)
        check_param(o, "pv_high", _finite(self.pv_high) and self.pv_high > self.pv_low,
                    f"a finite number above pv_low ({self.pv_low})", self.pv_high)  # fmt: skip
        if self.kind == "integrating" and self.second_time_constant_s > 0:
            raise ParameterError(
                "The 'second_time_constant_s' parameter of Process must be 0 for an "
                f"integrating process. Got {self.second_time_constant_s!r} instead.",
                params=("second_time_constant_s",),
            )

    def delay_samples(self, dt: float) -> int:
        """The dead time in whole samples of ``dt``."""
        return round(self.dead_time_s / dt)

    def vector(self, dt: float) -> NDArray[np.float64]:
        """The parameter vector the compiled loop reads, for the step ``dt``."""
        v = np.empty(N_PPARAM)
        v[P_KIND] = float(PROCESS_KINDS.index(self.kind))
        v[P_GAIN] = self.gain
        v[P_TAU1] = self.time_constant_s
        v[P_TAU2] = self.second_time_constant_s
        v[P_BIAS] = self.bias
        v[P_DELAY] = float(self.delay_samples(dt))
        v[P_LOW] = self.pv_low
        v[P_HIGH] = self.pv_high
        return v

    def steady_input(self, pv: float) -> float:
        """The process input (%) that holds ``pv`` at rest."""
        if self.kind == "integrating":
            return self.bias
        return (pv - self.bias) / self.gain

    def initial_state(self, v: float, pv: float) -> NDArray[np.float64]:
        """The state at rest under the input ``v`` (%); ``pv`` is an integrating PV's level."""
        s = np.zeros(N_PSTATE)
        if self.kind == "integrating":
            s[PS_X1] = s[PS_X2] = v
            s[PS_PV] = min(max(pv, self.pv_low), self.pv_high)
        else:
            s[PS_X1] = s[PS_X2] = self.gain * v
            s[PS_PV] = self.bias + self.gain * v
        return s

    def describe(self) -> str:
        """One line: kind, gain and times."""
        if self.kind == "integrating":
            text = f"integrating, K {self.gain:.3g} %/s per %"
        else:
            text = f"first order, K {self.gain:.3g}, tau {self.time_constant_s:g} s"
            if self.second_time_constant_s > 0:
                text += f" + {self.second_time_constant_s:g} s"
        if self.kind == "integrating" and self.time_constant_s > 0:
            text += f", lag {self.time_constant_s:g} s"
        return text + f", dead time {self.dead_time_s:g} s"


#: The presets of the usual loop types: what each stands for, and its process.
LOOP_TYPES: dict[str, tuple[str, Process]] = {
    "fopdt": (
        "first order plus dead time: gain 1, 30 s, dead time 2 s",
        Process("first_order", 1.0, 30.0, 2.0),
    ),
    "flow": (
        "fast flow loop: gain 1, 1.5 s, dead time 0.3 s (the valve dominates)",
        Process("first_order", 1.0, 1.5, 0.3),
    ),
    "pressure": (
        "gas pressure: gain 1, 10 s, dead time 1 s",
        Process("first_order", 1.0, 10.0, 1.0),
    ),
    "level": (
        "integrating level: 0.01 %/s per % of valve travel, lag 2 s, dead time 1 s, "
        "balanced at 50 %",
        Process("integrating", 0.01, 2.0, 1.0, bias=50.0),
    ),
    "temperature": (
        "slow temperature: gain 1, 300 s + 30 s, dead time 20 s",
        Process("first_order", 1.0, 300.0, 20.0, second_time_constant_s=30.0),
    ),
}


def process_preset(loop_type: str) -> Process:
    """The process of a loop type of :data:`LOOP_TYPES`."""
    if loop_type not in LOOP_TYPES:
        raise ParameterError(
            f"The 'loop_type' parameter must be one of {', '.join(LOOP_TYPES)}. "
            f"Got {loop_type!r} instead.",
            params=("loop_type",),
        )
    return LOOP_TYPES[loop_type][1]


def tuned_pi(process: Process, *, valve_lag_s: float = 1.0, speed: float = 1.0) -> PIDController:
    """A PI tuning for ``process`` by the SIMC rules, robust by default.

    The valve's lag ``valve_lag_s`` adds to the dead time; the closed-loop time constant is
    ``tau_c = 2 theta / speed`` (``speed`` 1: robust; 2 or more: aggressive, as loops tuned
    for speed are). For a second lag the half rule moves half of it to the dead time. Reverse
    action for a positive gain, direct for a negative one.

    Examples
    --------
    >>> tuned_pi(process_preset("fopdt")).describe()
    'PI, Kc 3.33, Ti 30 s, reverse acting, output 0..100 %'
    """
    if not (_finite(valve_lag_s) and valve_lag_s >= 0):
        raise ParameterError(f"The 'valve_lag_s' parameter must be >= 0. Got {valve_lag_s!r}.")
    if not (_finite(speed) and speed > 0):
        raise ParameterError(f"The 'speed' parameter must be positive. Got {speed!r}.")
    k = abs(process.gain)
    action = "reverse" if process.gain > 0 else "direct"
    theta = process.dead_time_s + valve_lag_s + process.second_time_constant_s / 2
    theta = max(theta, 1e-3)
    tauc = 2 * theta / speed
    if process.kind == "integrating":
        theta += process.time_constant_s
        tauc = 2 * theta / speed
        return PIDController(gain=1 / (k * (tauc + theta)), integral_time_s=4 * (tauc + theta),
                             action=action)  # fmt: skip
    tau = process.time_constant_s + process.second_time_constant_s / 2
    tau = max(tau, 1e-3)
    return PIDController(gain=tau / (k * (tauc + theta)),
                         integral_time_s=min(tau, 4 * (tauc + theta)), action=action)  # fmt: skip


@numba.njit(cache=True, inline="always")
def _lag(x: float, v: float, tau: float, dt: float) -> float:
    if tau <= 0.0:
        return v
    a = math.exp(-dt / tau)
    return a * x + (1.0 - a) * v


@numba.njit(cache=True, inline="always")
def process_step(
    p: NDArray[np.float64], s: NDArray[np.float64], buf: NDArray[np.float64], v: float,
    dt: float,
) -> float:  # fmt: skip
    """Advance the process over one sample under the input ``v`` (%); returns the new PV.

    ``buf`` (length ``delay + 1``) is the dead time's ring of past inputs.
    """
    head = int(s[PS_HEAD])
    buf[head] = v
    head = head + 1 if head + 1 < buf.size else 0
    s[PS_HEAD] = head
    vd = buf[head] if buf.size > 1 else v
    if p[P_KIND] == 0.0:
        s[PS_X1] = _lag(s[PS_X1], p[P_GAIN] * vd, p[P_TAU1], dt)
        s[PS_X2] = _lag(s[PS_X2], s[PS_X1], p[P_TAU2], dt) if p[P_TAU2] > 0 else s[PS_X1]
        s[PS_PV] = p[P_BIAS] + s[PS_X2]
    else:
        s[PS_X1] = _lag(s[PS_X1], vd, p[P_TAU1], dt)
        pv = s[PS_PV] + p[P_GAIN] * dt * (s[PS_X1] - p[P_BIAS])
        s[PS_PV] = min(max(pv, p[P_LOW]), p[P_HIGH])
    return s[PS_PV]
