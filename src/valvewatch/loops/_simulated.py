"""Simulated loops with known answers: a sticking valve in the closed-loop simulator.

:func:`stiction_actuator` puts Choudhury's or He's data-driven stiction model
(``valve.choudhury_step`` / ``valve.he_step``) in the valve slot of
:func:`valvewatch.closedloop.simulate_loop`; :func:`simulated_case` runs one loop of a
:class:`SimulatedCase` (a loop type, the valve's stiction or a healthy valve under
aggressive tuning or an outside oscillation) and returns it as a
:class:`~valvewatch.data.LoopRecord`; :func:`simulated_cases` draws the benchmark's set.
Every case carries its seed: the same case gives the same record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import check_param
from .._rng import RngLike, as_generator
from ..closedloop import (
    Actuator,
    Historian,
    LoadDisturbance,
    SetpointSchedule,
    process_preset,
    simulate_loop,
    tuned_pi,
)
from ..data import LoopRecord
from ..valve import ChoudhuryState, HeState, choudhury_step, he_step

__all__ = [
    "CASE_KINDS",
    "SIMULATED_LOOP_TYPES",
    "SimulatedCase",
    "simulated_case",
    "simulated_cases",
    "stiction_actuator",
]

#: The simulator's loop types the benchmark uses, with the recording interval (s) and the
#: record's length (s) for each: about 1500 samples, the loop's dynamics resolved.
SIMULATED_LOOP_TYPES: dict[str, tuple[float, float]] = {
    "flow": (1.0, 1500.0),
    "pressure": (1.0, 1500.0),
    "level": (10.0, 15000.0),
    "temperature": (10.0, 15000.0),
}
CASE_KINDS = ("stiction", "aggressive", "outside")
_STEP = {"flow": 0.1, "pressure": 0.2, "level": 1.0, "temperature": 2.0}


@numba.njit(cache=True)
def _stiction_step(
    state: NDArray[np.float64], prm: NDArray[np.float64], u: float, k: int, dt: float
) -> tuple[float, float, float]:
    """One sample of the data-driven valve: it answers the OP at once (position at t_k)."""
    op = 100.0 * u
    if prm[2] == 0.0:
        cs = ChoudhuryState(state[0], state[1], state[2], state[3], state[4], state[5])
        cs, y = choudhury_step(cs, op, prm[0], prm[1])
        state[0], state[2], state[3], state[4], state[5] = (
            cs.op_pct, cs.direction, cs.stuck, cs.slip_low_pct, cs.slip_high_pct)  # fmt: skip
    else:
        _, y = he_step(HeState(state[1]), op, prm[0], prm[1])
    state[1] = y
    return y / 100.0, y / 100.0, y / 100.0


def stiction_actuator(size_pct: float, slip_jump_pct: float, model: str = "choudhury") -> Actuator:
    """Choudhury's (or He's) sticking valve for the closed-loop simulator's valve slot."""
    check_param("stiction_actuator", "model", model in ("choudhury", "he"),
                "'choudhury' or 'he'", model)  # fmt: skip
    s, j = float(size_pct), float(slip_jump_pct)
    for name, v in (("size_pct", s), ("slip_jump_pct", j)):
        check_param("stiction_actuator", name, 0.0 <= v <= 100.0, "a % in 0..100", v)

    def prepare(u0: float, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        x = min(max(100.0 * u0, 0.0), 100.0)
        half = 0.5 * (s + j)
        return np.array([s, j, 0.0 if model == "choudhury" else 1.0]), np.array(
            [x, x, 0.0, 1.0, x - half, x + half]
        )

    label = f"{model}'s stiction model: S {s:g} %, J {j:g} %"
    return Actuator(model, _stiction_step, prepare, label)


@dataclass(frozen=True)
class SimulatedCase:
    """One simulated loop with its known answer.

    Attributes
    ----------
    loop_type : str
        One of :data:`SIMULATED_LOOP_TYPES`.
    kind : str
        ``"stiction"`` (a sticking valve, robust tuning), ``"aggressive"`` (a healthy
        valve, the PI three times faster than the robust tuning) or ``"outside"`` (a
        healthy valve, an outside oscillating load).
    size_pct, slip_jump_pct : float
        The valve's S and J (0 for a healthy valve).
    model : str
        ``"choudhury"`` or ``"he"``.
    seed : int
        The simulation's seed.
    """

    loop_type: str
    kind: str
    size_pct: float
    slip_jump_pct: float
    model: str
    seed: int

    @property
    def stiction(self) -> bool:
        return self.kind == "stiction"


def simulated_case(case: SimulatedCase) -> LoopRecord:
    """The recorded loop of ``case``, as a loop record (``time_s, sp, pv, op``, auto)."""
    sample_s, duration = SIMULATED_LOOP_TYPES[case.loop_type]
    process = process_preset(case.loop_type)
    g = as_generator(case.seed)
    speed = 3.0 if case.kind == "aggressive" else 1.0
    valve = stiction_actuator(case.size_pct, case.slip_jump_pct, case.model)
    period = float(g.uniform(20.0, 60.0)) * sample_s
    load = LoadDisturbance(
        walk_std=0.01,
        walk_bound=(-3.0, 3.0),
        oscillation_amplitude=3.0 if case.kind == "outside" else 0.0,
        oscillation_period_s=period,
    )
    rec = simulate_loop(
        duration, dt=_STEP[case.loop_type], valve=valve, process=process,
        controller=tuned_pi(process, speed=speed),
        setpoint=SetpointSchedule(start=float(g.uniform(35.0, 65.0)), interval_s=None),
        load=load, pv_noise_std=0.01, historian=Historian(sample_s=sample_s),
        rng=int(g.integers(2**31)),
    )  # fmt: skip
    tag = {"flow": "FIC", "pressure": "PIC", "level": "LIC", "temperature": "TIC"}
    return LoopRecord(
        op=rec.op, pv=rec.pv, sp=rec.sp, dt=rec.dt, time_s=rec.time_s - rec.time_s[0],
        tag=f"SIM-{tag[case.loop_type]}{case.seed}", loop_type=case.loop_type,
        loop_type_source="given", source=f"simulated {case.kind} {case.loop_type} #{case.seed}",
    )  # fmt: skip


def simulated_cases(n: int = 10, rng: RngLike = 0) -> list[SimulatedCase]:
    """``n`` cases of each (loop type, kind): stiction S uniform in 1..10 %, J in 0..S,
    Choudhury's model for half of them and He's for the other half; healthy valves under
    aggressive tuning and under an outside oscillation."""
    g = as_generator(rng)
    out = []
    for lt in SIMULATED_LOOP_TYPES:
        for kind in CASE_KINDS:
            for i in range(n):
                s = float(g.uniform(1.0, 10.0)) if kind == "stiction" else 0.0
                j = float(g.uniform(0.0, s)) if kind == "stiction" else 0.0
                model = "choudhury" if i % 2 == 0 else "he"
                out.append(SimulatedCase(lt, kind, s, j, model, int(g.integers(2**31))))
    return out
