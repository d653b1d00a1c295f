"""The closed-loop simulation: :func:`simulate_loop` and its result :class:`SimulatedLoop`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from .._rng import RngLike, as_generator
from ._actuators import Actuator, paper_valve
from ._controller import PIDController
from ._historian import Historian
from ._kernel import N_DRIVE, N_TRACE, T_MEAS, T_OP, T_POS, T_PV, T_PVM, run
from ._process import PS_PV, Process, process_preset, tuned_pi
from ._schedules import LoadDisturbance, ManualStretches, SetpointSchedule

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["LOOP_COLUMNS", "LoopTrace", "SimulatedLoop", "simulate_loop"]

Array = NDArray[np.float64]

#: The recorded columns, in the order of the file (``mode`` follows when there is manual).
LOOP_COLUMNS = ("time_s", "sp", "pv", "op", "pressure_kpa", "position")


@dataclass(frozen=True)
class LoopTrace:
    """The loop at its simulation step, before the historian (the known answer).

    Attributes
    ----------
    time_s, sp, op, load, pv, pv_measured : ndarray
        Time, setpoint (%), controller output (%), load (%), true and transmitted PV (%).
    position : ndarray
        The stem's true position, fraction of stroke.
    measured : ndarray
        The position transmitter's reading (with any sensor fault, before noise).
    manual : ndarray of bool
        Whether the loop was in manual.
    dt : float
        Simulation step, s.
    """

    time_s: Array
    sp: Array
    op: Array
    load: Array
    pv: Array
    pv_measured: Array
    position: Array
    measured: Array
    manual: NDArray[np.bool_]
    dt: float


@dataclass(frozen=True)
class SimulatedLoop:
    """What the historian recorded of a simulated loop, and how it was made.

    Attributes
    ----------
    time_s, sp, pv, op, pressure_kpa, position : ndarray of shape (n,)
        The recorded columns (``LOOP_COLUMNS``): time, setpoint, process variable and
        controller output in %, the actuator pressure the output stands for (kPa), the
        recorded stem position (fraction of stroke).
    mode : ndarray of int
        1 where the loop was in auto, 0 in manual.
    spikes, frozen : ndarray of bool
        The recorded samples the historian spiked and froze (the known answer for
        signal-problem detection).
    dt : float
        Recording interval, s.
    trace : LoopTrace
        The loop at the simulation step.
    settings : dict
        What made the record (valve, process, controller, schedules, historian, seed): JSON-able.
    """

    time_s: Array
    sp: Array
    pv: Array
    op: Array
    pressure_kpa: Array
    position: Array
    mode: NDArray[np.int8]
    spikes: NDArray[np.bool_]
    frozen: NDArray[np.bool_]
    dt: float
    trace: LoopTrace
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        """Recorded samples."""
        return int(self.time_s.size)

    @property
    def has_manual(self) -> bool:
        """Whether any recorded sample is in manual."""
        return bool((self.mode == 0).any())

    @property
    def u(self) -> Array:
        """The valve input normalised 0..1 (the controller output / 100), as a detector reads it."""
        return self.op / 100.0

    @property
    def y(self) -> Array:
        """The recorded position, fraction of stroke."""
        return self.position

    def columns(self) -> dict[str, NDArray[Any]]:
        """The file's columns by name (``mode`` only when there is manual)."""
        out: dict[str, NDArray[Any]] = {k: getattr(self, k) for k in LOOP_COLUMNS}
        if self.has_manual:
            out["mode"] = self.mode
        return out

    def to_frame(self) -> pd.DataFrame:
        """The record as a table with the columns of :meth:`columns`."""
        import pandas as pd

        return pd.DataFrame(self.columns())


def _check_args(duration_s: float, dt: float, pv_noise_std: float) -> int:
    for name, v in (("duration_s", duration_s), ("dt", dt)):
        if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                and v > 0):  # fmt: skip
            raise ParameterError(
                f"The '{name}' parameter must be a positive number of seconds. Got {v!r}.",
                params=(name,),
            )
    ok = isinstance(pv_noise_std, int | float) and math.isfinite(pv_noise_std)
    if not (ok and pv_noise_std >= 0):
        raise ParameterError(
            f"The 'pv_noise_std' parameter must be a non-negative %. Got {pv_noise_std!r}.",
            params=("pv_noise_std",),
        )
    n = round(duration_s / dt)
    if n < 2:
        raise ParameterError(
            f"The 'duration_s' parameter ({duration_s:g} s) must cover at least 2 steps of "
            f"dt ({dt:g} s).",
            params=("duration_s",),
        )
    return n


def _manual_op(manual_op: ArrayLike | None, n: int) -> Array:
    if manual_op is None:
        return np.full(n, np.nan)
    a = np.asarray(manual_op, dtype=np.float64)
    if a.shape != (n,):
        raise ParameterError(
            f"The 'manual_op' argument must have one value per simulation step ({n}). "
            f"Got shape {a.shape}.",
            params=("manual_op",),
        )
    if np.isinf(a).any():
        raise ParameterError("The 'manual_op' argument contains infinite values.")
    return a


def _settings(
    valve: Actuator, process: Process, controller: PIDController, historian: Historian,
    duration_s: float, dt: float, pv_noise_std: float, seed: object,
) -> dict[str, Any]:  # fmt: skip
    return {
        "valve": valve.label,
        "valve_model": valve.name,
        "process": process.describe(),
        "controller": controller.describe(),
        "historian": historian.describe(),
        "duration_s": duration_s,
        "dt": dt,
        "pv_noise_std": pv_noise_std,
        "seed": seed if isinstance(seed, int) else None,
    }


_SETPOINT = SetpointSchedule()
_NO_LOAD = LoadDisturbance()
_HISTORIAN = Historian()


def simulate_loop(
    duration_s: float = 3600.0,
    *,
    dt: float = 0.1,
    valve: Actuator | None = None,
    process: Process | str = "fopdt",
    controller: PIDController | None = None,
    setpoint: SetpointSchedule = _SETPOINT,
    load: LoadDisturbance = _NO_LOAD,
    manual: ManualStretches | None = None,
    manual_op: ArrayLike | None = None,
    pv_noise_std: float = 0.0,
    historian: Historian = _HISTORIAN,
    rng: RngLike = None,
) -> SimulatedLoop:
    """Simulate a valve inside a feedback loop and what a historian records of it.

    Parameters
    ----------
    duration_s : float
        Length of the record, s.
    dt : float
        Simulation step, s (the controller's scan, the valve's and the process's step).
    valve : Actuator, optional
        The valve slot: :func:`paper_valve` (default, healthy), :func:`damadics_valve`, or
        any :class:`Actuator`.
    process : Process or str
        The process, or a loop type of :data:`LOOP_TYPES`.
    controller : PIDController, optional
        Default: :func:`tuned_pi` of the process (robust SIMC tuning).
    setpoint : SetpointSchedule
        Default: random steps every 120..300 s to levels in 30..70 %.
    load : LoadDisturbance
        Default: none.
    manual : ManualStretches, optional
        Stretches in manual; there the output is ``manual_op`` (NaN: held).
    manual_op : array_like of shape (n,), optional
        The operator's output in manual, %, per simulation step.
    pv_noise_std : float
        Noise of the PV transmitter, %; it enters the loop (the controller reads it).
    historian : Historian
        Recording interval and artefacts (default: every step, none).
    rng : numpy.random.Generator, int or None
        The seed. Separate streams (spawned in this order) draw the setpoint, the load,
        the manual stretches, the PV noise, the position noise and the historian's
        artefacts, so changing one leaves the others as they were (a faulty and a healthy
        valve under the same seed see the same schedules).

    Returns
    -------
    SimulatedLoop

    Examples
    --------
    >>> rec = simulate_loop(600.0, rng=0)
    >>> rec.n_samples, round(float(rec.time_s[-1]), 1)
    (6000, 599.9)
    """
    n = _check_args(duration_s, dt, pv_noise_std)
    valve = paper_valve() if valve is None else valve
    if not isinstance(valve, Actuator):
        raise ParameterError(f"The 'valve' argument must be an Actuator. Got {valve!r}.")
    proc = process_preset(process) if isinstance(process, str) else process
    if not isinstance(proc, Process):
        raise ParameterError(f"The 'process' argument must be a Process or a loop type. "
                             f"Got {process!r}.")  # fmt: skip
    ctrl = tuned_pi(proc) if controller is None else controller
    m = historian.every(dt)
    streams = as_generator(rng).spawn(6)
    sp = setpoint.signal(n, dt, streams[0])
    ld = load.signal(n, dt, streams[1])
    man = (manual or ManualStretches()).signal(n, dt, streams[2])
    mop = _manual_op(manual_op, n)
    pv_noise = streams[3].normal(0.0, pv_noise_std, n) if pv_noise_std > 0 else np.zeros(n)
    trace = _run(valve, proc, ctrl, sp, ld, man, mop, pv_noise, dt)
    settings = _settings(valve, proc, ctrl, historian, float(duration_s), float(dt),
                         float(pv_noise_std), rng)  # fmt: skip
    return _record(trace, valve, historian, m, streams[4], streams[5], settings)


def _run(
    valve: Actuator, proc: Process, ctrl: PIDController, sp: Array, ld: Array,
    man: NDArray[np.bool_], mop: Array, pv_noise: Array, dt: float,
) -> LoopTrace:  # fmt: skip
    """Initial state at rest at the first setpoint, then the compiled loop."""
    n = sp.size
    pos0 = min(max((proc.steady_input(float(sp[0])) - ld[0]) / 100.0, 0.0), 1.0)
    op0 = min(max(100.0 * pos0, ctrl.op_low), ctrl.op_high)
    if man[0] and not math.isnan(mop[0]):
        op0 = min(max(float(mop[0]), ctrl.op_low), ctrl.op_high)
    vprm, vstate = valve.prepare(op0 / 100.0, dt)
    v0 = 100.0 * pos0 + ld[0]
    pstate = proc.initial_state(v0, float(sp[0]))
    delay = np.full(proc.delay_samples(dt) + 1, v0)
    cstate = ctrl.initial_state(op0, float(sp[0]), float(pstate[PS_PV]))
    out = np.empty((N_TRACE, n))
    drive = np.empty((N_DRIVE, n))
    drive[:] = sp, man, mop, ld, pv_noise  # the rows D_SP, D_MANUAL, D_OP, D_LOAD, D_PVN
    run(valve.step, np.ascontiguousarray(vstate, dtype=np.float64),
        np.ascontiguousarray(vprm, dtype=np.float64), drive, ctrl.vector(), cstate,
        proc.vector(dt), pstate, delay, float(dt), float(op0), out)  # fmt: skip
    return LoopTrace(
        time_s=np.arange(n, dtype=np.float64) * dt, sp=sp, op=out[T_OP], load=ld, pv=out[T_PV],
        pv_measured=out[T_PVM], position=out[T_POS], measured=out[T_MEAS], manual=man, dt=dt,
    )  # fmt: skip


def _record(
    trace: LoopTrace, valve: Actuator, historian: Historian, m: int,
    noise_rng: np.random.Generator, art_rng: np.random.Generator, settings: dict[str, Any],
) -> SimulatedLoop:  # fmt: skip
    """Sample the trace as the historian does and apply its artefacts."""
    position = trace.measured
    if historian.position_noise_std > 0:
        position = position + noise_rng.normal(0.0, historian.position_noise_std, position.size)
    cols = {
        "sp": historian.sample(trace.sp, m),
        "pv": historian.sample(trace.pv_measured, m),
        "op": historian.sample(trace.op, m),
        "position": historian.sample(position, m),
    }
    cols["pressure_kpa"] = valve.pressure_kpa(cols["op"])
    lo, hi = valve.input_range_kpa
    spans = {"sp": 100.0, "pv": 100.0, "op": 100.0, "position": 1.0, "pressure_kpa": hi - lo}
    dt_rec = trace.dt * m
    cols, spikes, frozen = historian.apply(cols, spans, dt_rec, art_rng)
    n = cols["sp"].size
    mode = np.where(trace.manual[: n * m : m], 0, 1).astype(np.int8)
    return SimulatedLoop(
        time_s=np.arange(n, dtype=np.float64) * dt_rec, sp=cols["sp"], pv=cols["pv"], op=cols["op"],
        pressure_kpa=cols["pressure_kpa"], position=cols["position"], mode=mode,
        spikes=spikes, frozen=frozen, dt=dt_rec, trace=trace, settings=settings,
    )  # fmt: skip
