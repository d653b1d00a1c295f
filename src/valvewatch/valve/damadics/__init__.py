"""The DAMADICS benchmark actuator (DABLib v1.22) and its faults.

A second valve model beside the paper's: a physical model of an industrial actuator --
positioner with E/P transducer and digital P controller, spring-and-diaphragm servomotor,
equal-percentage control valve with choked flow and a bypass -- after the DAMADICS
Actuator Benchmark Library, with the parameters of the three Lublin actuators and the
benchmark's faults f1..f19.

>>> import numpy as np
>>> from valvewatch.valve.damadics import ActuatorFault, simulate_actuator
>>> r = simulate_actuator(np.full(60, 0.5), 3.5e6, 2.6e6, 43.0, noise=False,
...                       faults=[ActuatorFault("f16", 0.75, start_s=30.0)])
>>> float(r.pz_pa[0]), float(r.pz_pa[-1])  # supply pressure, Pa, before and after
(600000.0, 150000.0)

:func:`advance_compiled` (with :func:`pack_params`, :func:`initial_state` and the layout
constants ``N_OUT``, ``O_X``, ``O_XM``, ``S_XPREV``) is the numba-compiled kernel that
advances one actuator over output samples, for compiled code that puts the actuator inside a
loop (``valvewatch.closedloop``).
"""

from typing import TYPE_CHECKING

from ..._lazy import lazy_attributes

if TYPE_CHECKING:
    from ._faults import (
        BENCHMARK_STRENGTHS,
        DAMADICS_FAULT_KINDS,
        DAMADICS_FAULTS,
        FAULT_KIND_EXPECTED,
        ActuatorFault,
        FaultDefinition,
        fault_signal,
    )
    from ._model import N_OUT, O_X, O_XM, S_XPREV, advance_compiled, initial_state, pack_params
    from ._params import A1, A2, A3, ACTUATORS, ActuatorParams, get_actuator
    from ._simulate import NOISE_STD, ActuatorResponse, simulate_actuator

# Each name is imported from its module on first use: the fault table
# (``valvewatch.valve`` registers the kinds f1..f19 at import) needs ``_faults`` only, not
# the numba-compiled model.
_WHERE = {
    **dict.fromkeys(
        "BENCHMARK_STRENGTHS DAMADICS_FAULT_KINDS DAMADICS_FAULTS FAULT_KIND_EXPECTED ActuatorFault"
        " FaultDefinition fault_signal".split(),
        "._faults",
    ),
    **dict.fromkeys(
        "N_OUT O_X O_XM S_XPREV advance_compiled initial_state pack_params".split(), "._model"
    ),
    **dict.fromkeys("A1 A2 A3 ACTUATORS ActuatorParams get_actuator".split(), "._params"),
    **dict.fromkeys("NOISE_STD ActuatorResponse simulate_actuator".split(), "._simulate"),
}
__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)

__all__ = [
    "A1",
    "A2",
    "A3",
    "ACTUATORS",
    "BENCHMARK_STRENGTHS",
    "DAMADICS_FAULTS",
    "DAMADICS_FAULT_KINDS",
    "FAULT_KIND_EXPECTED",
    "NOISE_STD",
    "N_OUT",
    "O_X",
    "O_XM",
    "S_XPREV",
    "ActuatorFault",
    "ActuatorParams",
    "ActuatorResponse",
    "FaultDefinition",
    "advance_compiled",
    "fault_signal",
    "get_actuator",
    "initial_state",
    "pack_params",
    "simulate_actuator",
]
