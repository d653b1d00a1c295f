"""A valve inside a feedback loop, and what a plant historian records of it.

:func:`simulate_loop` puts an actuator model (the paper's valve, :func:`paper_valve`; the
DAMADICS actuator, :func:`damadics_valve`; Choudhury's or He's data-driven stiction model,
:func:`stiction_valve`; or any :class:`Actuator`: a compiled per-sample step function of the
valve's state and input) inside a PI(D) loop
(:class:`PIDController`) with a process (:class:`Process`, or a loop type of
:data:`LOOP_TYPES`), a setpoint schedule, load disturbances and manual stretches, runs the
sequential loop (controller -> valve -> process -> sensor) in one compiled kernel, and
records it as a historian does (:class:`Historian`: sampling, quantisation, spikes, frozen
stretches). The result, :class:`LoopRecord`, has the columns of ``valvewatch simulate
--loop`` (``time_s, sp, pv, op, pressure_kpa, position``, and ``mode`` where the loop was in
manual) and the loop's own traces at the simulation step (the known answers).

>>> from valvewatch.closedloop import simulate_loop
>>> rec = simulate_loop(300.0, process="flow", rng=1)
>>> sorted(rec.columns())
['op', 'position', 'pressure_kpa', 'pv', 'sp', 'time_s']
"""

from ._actuators import Actuator, damadics_valve, paper_valve
from ._controller import ACTIONS, PIDController
from ._historian import SAMPLING_MODES, Historian
from ._kernel import run_loop
from ._process import LOOP_TYPES, PROCESS_KINDS, Process, process_preset, tuned_pi
from ._schedules import LoadDisturbance, ManualStretches, SetpointSchedule
from ._simulate import LOOP_COLUMNS, LoopRecord, LoopTrace, simulate_loop
from ._stiction_valves import stiction_valve

__all__ = [
    "ACTIONS",
    "LOOP_COLUMNS",
    "LOOP_TYPES",
    "PROCESS_KINDS",
    "SAMPLING_MODES",
    "Actuator",
    "Historian",
    "LoadDisturbance",
    "LoopRecord",
    "LoopTrace",
    "ManualStretches",
    "PIDController",
    "Process",
    "SetpointSchedule",
    "damadics_valve",
    "paper_valve",
    "process_preset",
    "run_loop",
    "simulate_loop",
    "stiction_valve",
    "tuned_pi",
]
