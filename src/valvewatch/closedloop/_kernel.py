"""The compiled sample loop: controller -> valve -> process -> sensor, one sample at a time.

At each sample ``k``: the transmitter reads the PV (plus its noise); the controller computes
the output from the setpoint (or takes the operator's output in manual; a NaN there holds
the last output, ``op0`` before the first); the valve moves over the sample under that
output (its position at ``t_k`` and the transmitter's reading recorded); the process moves
over the sample under the valve's mean position over it plus the load.

The valve is the one piece that changes. :func:`run_loop` takes any actuator's step
function as an argument and is compiled for it in each process that uses it (numba cannot
cache a kernel specialised on a function argument); each built-in actuator has its own
kernel that calls its step function by name and is cached on disk (:data:`CACHED_RUNNERS`).
Both share the two halves of a sample (:func:`_before_valve`, :func:`_after_valve`).

Arguments of the kernels: ``vstate``, ``vprm`` (the actuator's state and parameters);
``drive`` of shape (5, n): setpoint, manual (1.0 / 0.0), the operator's output, load and
PV noise per sample; the controller's parameters and state; the process's parameters,
state and dead-time ring; ``dt``; ``op0``; ``out`` of shape (N_TRACE, n).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from ._actuators import damadics_step, paper_step
from ._controller import pid_output
from ._process import PS_PV, process_step
from ._stiction_valves import choudhury_loop_step, he_loop_step

__all__ = ["CACHED_RUNNERS", "D_LOAD", "D_MANUAL", "D_OP", "D_PVN", "D_SP", "N_DRIVE",
           "N_TRACE", "TRACE_NAMES", "run", "run_loop"]  # fmt: skip

Array = NDArray[np.float64]

#: Rows of the kernel's output, one value per sample.
TRACE_NAMES = ("op", "position", "measured", "pv", "pv_measured")
T_OP, T_POS, T_MEAS, T_PV, T_PVM = range(5)
N_TRACE = 5
#: Rows of the kernel's input ``drive``.
D_SP, D_MANUAL, D_OP, D_LOAD, D_PVN = range(5)
N_DRIVE = 5


@numba.njit(cache=True, inline="always")
def _before_valve(
    k: int, drive: Array, cprm: Array, cstate: Array, pstate: Array, dt: float, op: float,
    out: Array,
) -> float:  # fmt: skip
    """The PV read and the controller's output at sample ``k`` (recorded in ``out``)."""
    pv = pstate[PS_PV]
    pvm = pv + drive[D_PVN, k]
    manual = drive[D_MANUAL, k] > 0.5
    given = drive[D_OP, k]
    if manual and given != given:  # NaN: hold the output
        given = op
    op = pid_output(cprm, cstate, drive[D_SP, k], pvm, dt, manual, given)
    out[T_OP, k] = op
    out[T_PV, k] = pv
    out[T_PVM, k] = pvm
    return op


@numba.njit(cache=True, inline="always")
def _after_valve(
    k: int, pos: float, meas: float, pos_end: float, drive: Array, pprm: Array,
    pstate: Array, delay: Array, dt: float, out: Array,
) -> None:  # fmt: skip
    """The valve's sample recorded, and the process moved over the sample."""
    out[T_POS, k] = pos
    out[T_MEAS, k] = meas
    process_step(pprm, pstate, delay, 50.0 * (pos + pos_end) + drive[D_LOAD, k], dt)


@numba.njit
def run_loop(
    step: Any, vstate: Array, vprm: Array, drive: Array, cprm: Array, cstate: Array,
    pprm: Array, pstate: Array, delay: Array, dt: float, op0: float, out: Array,
) -> None:  # fmt: skip
    """The loop with any actuator's step function (compiled anew in each process)."""
    op = op0
    for k in range(drive.shape[1]):
        op = _before_valve(k, drive, cprm, cstate, pstate, dt, op, out)
        pos, meas, pos_end = step(vstate, vprm, op / 100.0, k, dt)
        _after_valve(k, pos, meas, pos_end, drive, pprm, pstate, delay, dt, out)


@numba.njit(cache=True)
def _run_paper(
    vstate: Array, vprm: Array, drive: Array, cprm: Array, cstate: Array, pprm: Array,
    pstate: Array, delay: Array, dt: float, op0: float, out: Array,
) -> None:  # fmt: skip
    op = op0
    for k in range(drive.shape[1]):
        op = _before_valve(k, drive, cprm, cstate, pstate, dt, op, out)
        pos, meas, pos_end = paper_step(vstate, vprm, op / 100.0, k, dt)
        _after_valve(k, pos, meas, pos_end, drive, pprm, pstate, delay, dt, out)


@numba.njit(cache=True)
def _run_damadics(
    vstate: Array, vprm: Array, drive: Array, cprm: Array, cstate: Array, pprm: Array,
    pstate: Array, delay: Array, dt: float, op0: float, out: Array,
) -> None:  # fmt: skip
    op = op0
    for k in range(drive.shape[1]):
        op = _before_valve(k, drive, cprm, cstate, pstate, dt, op, out)
        pos, meas, pos_end = damadics_step(vstate, vprm, op / 100.0, k, dt)
        _after_valve(k, pos, meas, pos_end, drive, pprm, pstate, delay, dt, out)


@numba.njit(cache=True)
def _run_choudhury(
    vstate: Array, vprm: Array, drive: Array, cprm: Array, cstate: Array, pprm: Array,
    pstate: Array, delay: Array, dt: float, op0: float, out: Array,
) -> None:  # fmt: skip
    op = op0
    for k in range(drive.shape[1]):
        op = _before_valve(k, drive, cprm, cstate, pstate, dt, op, out)
        pos, meas, pos_end = choudhury_loop_step(vstate, vprm, op / 100.0, k, dt)
        _after_valve(k, pos, meas, pos_end, drive, pprm, pstate, delay, dt, out)


@numba.njit(cache=True)
def _run_he(
    vstate: Array, vprm: Array, drive: Array, cprm: Array, cstate: Array, pprm: Array,
    pstate: Array, delay: Array, dt: float, op0: float, out: Array,
) -> None:  # fmt: skip
    op = op0
    for k in range(drive.shape[1]):
        op = _before_valve(k, drive, cprm, cstate, pstate, dt, op, out)
        pos, meas, pos_end = he_loop_step(vstate, vprm, op / 100.0, k, dt)
        _after_valve(k, pos, meas, pos_end, drive, pprm, pstate, delay, dt, out)


#: The cached kernel of each built-in step function.
CACHED_RUNNERS: dict[Any, Any] = {
    paper_step: _run_paper,
    damadics_step: _run_damadics,
    choudhury_loop_step: _run_choudhury,
    he_loop_step: _run_he,
}


def run(step: Any, *args: Any) -> None:
    """Run the loop with the cached kernel of ``step`` if it has one, else :func:`run_loop`."""
    runner = CACHED_RUNNERS.get(step)
    if runner is None:
        run_loop(step, *args)
    else:
        runner(*args)
