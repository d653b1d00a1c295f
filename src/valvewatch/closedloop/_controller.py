"""The loop's controller: a PI(D) with output limits, anti-windup, action and manual mode.

The controller is the ISA (standard, non-interacting) form in positional form,

    OP = I + Kc e + D,       e = SP - PV (reverse action) or PV - SP (direct action),

where the integral ``I`` (which also holds the bias that keeps the output where it is) grows
by ``Kc dt / Ti e`` per sample, and the derivative acts on the measurement, filtered with the
time constant ``Td / N``: ``D`` follows ``-Kc Td dPV/dt`` (backward difference). The output is
clipped to ``op_low..op_high``; while it is clipped, the integral is pulled back towards the
clipped output by back-calculation with the tracking time ``Tt`` (anti-windup). In manual
mode the operator's output is sent and the integral tracks it, so that the return to auto is
bumpless.

*Reverse action* (the default) is the usual case: the output rises when the measurement
falls below the setpoint (a flow loop with an air-to-open valve). *Direct action* raises the
output when the measurement rises (a level controlled by an outlet valve).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import check_param

__all__ = ["ACTIONS", "PIDController"]

ACTIONS = ("reverse", "direct")

# Layout of the controller's parameter vector (``PIDController.vector``) and state.
C_KC, C_TI, C_TD, C_N, C_SIGN, C_LOW, C_HIGH, C_TT, C_AW = range(9)
N_CPARAM = 9
CS_I, CS_D, CS_PV = range(3)
N_CSTATE = 3


def _finite(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class PIDController:
    """A PI or PID controller as a plant's DCS runs it (ISA form).

    Parameters
    ----------
    gain : float
        Proportional gain ``Kc``, % of output per % of measurement (> 0; the sign of the
        loop is set by ``action``).
    integral_time_s : float
        Integral (reset) time ``Ti``, s; ``math.inf`` for no integral action.
    derivative_time_s : float
        Derivative time ``Td``, s (0: a PI controller).
    derivative_filter : float
        ``N``: the derivative is filtered with the time constant ``Td / N`` (usual: 8..20).
    action : {'reverse', 'direct'}
        Reverse: the output rises when the measurement falls below the setpoint.
    op_low, op_high : float
        Output limits, % (0..100 for a valve's full range).
    tracking_time_s : float, optional
        Anti-windup tracking time ``Tt``, s; by default ``sqrt(Ti Td)`` for a PID and
        ``Ti`` for a PI, at least one sample.
    anti_windup : bool
        Back-calculation on (True) or off (the integral winds up while the output is at a
        limit).

    Examples
    --------
    >>> PIDController(gain=2.0, integral_time_s=20.0).describe()
    'PI, Kc 2, Ti 20 s, reverse acting, output 0..100 %'
    """

    gain: float = 1.0
    integral_time_s: float = 10.0
    derivative_time_s: float = 0.0
    derivative_filter: float = 10.0
    action: str = "reverse"
    op_low: float = 0.0
    op_high: float = 100.0
    tracking_time_s: float | None = None
    anti_windup: bool = True

    def __post_init__(self) -> None:
        o = "PIDController"
        check_param(o, "gain", _finite(self.gain) and self.gain > 0, "a positive number",
                    self.gain)  # fmt: skip
        ti = self.integral_time_s
        ok = isinstance(ti, int | float) and not isinstance(ti, bool) and ti > 0
        check_param(o, "integral_time_s", ok and not math.isnan(ti),
                    "a positive number of seconds or math.inf", ti)  # fmt: skip
        td = self.derivative_time_s
        check_param(o, "derivative_time_s", _finite(td) and td >= 0,
                    "a non-negative number of seconds", td)  # fmt: skip
        n = self.derivative_filter
        check_param(o, "derivative_filter", _finite(n) and n > 0, "a positive number", n)
        check_param(o, "action", self.action in ACTIONS, "'reverse' or 'direct'", self.action)
        check_param(o, "op_low", _finite(self.op_low), "a finite output in %", self.op_low)
        check_param(o, "op_high", _finite(self.op_high) and self.op_high > self.op_low,
                    f"a finite output in % above op_low ({self.op_low})", self.op_high)  # fmt: skip
        tt = self.tracking_time_s
        check_param(o, "tracking_time_s", tt is None or (_finite(tt) and tt > 0),
                    "None or a positive number of seconds", tt)  # fmt: skip
        check_param(o, "anti_windup", isinstance(self.anti_windup, bool), "True or False",
                    self.anti_windup)  # fmt: skip

    @property
    def kind(self) -> str:
        """``'PI'``, ``'PID'`` or ``'P'`` (no integral action), ``'PD'``."""
        i = math.isfinite(self.integral_time_s)
        d = self.derivative_time_s > 0
        return "P" + ("I" if i else "") + ("D" if d else "")

    def effective_tracking_time_s(self) -> float:
        """The anti-windup tracking time ``Tt`` used, s (before the one-sample minimum)."""
        if self.tracking_time_s is not None:
            return float(self.tracking_time_s)
        ti, td = self.integral_time_s, self.derivative_time_s
        if not math.isfinite(ti):
            return 1.0
        return math.sqrt(ti * td) if td > 0 else float(ti)

    def vector(self) -> NDArray[np.float64]:
        """The parameter vector the compiled loop reads."""
        v = np.empty(N_CPARAM)
        v[C_KC] = self.gain
        v[C_TI] = self.integral_time_s if math.isfinite(self.integral_time_s) else 0.0
        v[C_TD] = self.derivative_time_s
        v[C_N] = self.derivative_filter
        v[C_SIGN] = 1.0 if self.action == "reverse" else -1.0
        v[C_LOW] = self.op_low
        v[C_HIGH] = self.op_high
        v[C_TT] = self.effective_tracking_time_s()
        v[C_AW] = 1.0 if self.anti_windup else 0.0
        return v

    def initial_state(self, op: float, sp: float, pv: float) -> NDArray[np.float64]:
        """The state that outputs ``op`` at a setpoint ``sp`` and measurement ``pv`` (bumpless)."""
        s = np.zeros(N_CSTATE)
        sign = 1.0 if self.action == "reverse" else -1.0
        s[CS_I] = op - self.gain * sign * (sp - pv)
        s[CS_PV] = pv
        return s

    def describe(self) -> str:
        """One line: kind, gain, times, action and limits."""
        text = f"{self.kind}, Kc {self.gain:.3g}"
        if math.isfinite(self.integral_time_s):
            text += f", Ti {self.integral_time_s:.3g} s"
        if self.derivative_time_s > 0:
            text += f", Td {self.derivative_time_s:.3g} s"
        return text + f", {self.action} acting, output {self.op_low:g}..{self.op_high:g} %"


@numba.njit(cache=True, inline="always")
def pid_output(
    c: NDArray[np.float64], s: NDArray[np.float64], sp: float, pv: float, dt: float,
    manual: bool, op_manual: float,
) -> float:  # fmt: skip
    """One sample of the controller: the output, %; updates the state ``s``.

    ``c`` is :meth:`PIDController.vector`; in manual mode the output is ``op_manual``
    (clipped to the limits) and the integral tracks it.
    """
    kc, ti, td, sign = c[C_KC], c[C_TI], c[C_TD], c[C_SIGN]
    e = sign * (sp - pv)
    if td > 0.0:
        tf = td / c[C_N]
        s[CS_D] = (tf * s[CS_D] - kc * td * sign * (pv - s[CS_PV])) / (tf + dt)
    s[CS_PV] = pv
    p = kc * e
    if manual:
        op = min(max(op_manual, c[C_LOW]), c[C_HIGH])
        s[CS_I] = op - p - s[CS_D]
        return op
    v = s[CS_I] + p + s[CS_D]
    op = min(max(v, c[C_LOW]), c[C_HIGH])
    if ti > 0.0:
        s[CS_I] += kc * dt / ti * e
        if c[C_AW] > 0.0:
            s[CS_I] += min(1.0, dt / c[C_TT]) * (op - v)
    return op
