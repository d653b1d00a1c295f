"""The paper's first-principles pneumatic valve (Appendix A) and its faults, and the
data-driven stiction models (Choudhury's and He's, OP % to position %).

The fault kinds of every actuator model are one table (:func:`fault_kinds`); see
``valve/_faults.py`` for how to add one.

:func:`step_compiled` and :func:`fault_fraction_compiled` are the numba-compiled per-sample
pieces of :func:`simulate` (one sample of the valve under a held demand; a fault's ramp
fraction at a sample), for compiled code that puts the valve inside a loop
(``valvewatch.closedloop``) and must give :func:`simulate`'s numbers to the bit.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes
from ._damadics_faults import DAMADICS_MODEL, actuator_fault
from ._faults import (
    FaultKind,
    FaultSpec,
    actuator_models,
    fault_kind,
    fault_kinds,
    parse_fault,
    register_actuator_model,
    register_fault_kind,
)
from ._paper_faults import PAPER_MODEL
from ._params import ValveParams
from ._simulator import quantise, simulate, step

if TYPE_CHECKING:
    from ._kernel import fault_fraction_compiled, step_compiled
    from ._stiction import (
        STICTION_MODELS,
        ChoudhuryState,
        HeState,
        choudhury_state,
        choudhury_step,
        he_state,
        he_step,
        stiction_response,
    )

# The numba-compiled names are imported on first use: simulating the paper's valve, which
# runs in Python until a process has simulated much (``_simulator.PYTHON_RUN_LIMIT``), and
# the DAMADICS fault table need no numba.
_WHERE = {
    "fault_fraction_compiled": "._kernel",
    "step_compiled": "._kernel",
    **dict.fromkeys(
        "STICTION_MODELS ChoudhuryState HeState choudhury_state choudhury_step he_state he_step"
        " stiction_response".split(),
        "._stiction",
    ),
}
__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)

#: Names of the paper's valve's fault kinds (all models: :func:`fault_kinds`).
FAULT_KINDS: tuple[str, ...] = tuple(k.name for k in fault_kinds(PAPER_MODEL))

__all__ = [
    "DAMADICS_MODEL",
    "FAULT_KINDS",
    "PAPER_MODEL",
    "STICTION_MODELS",
    "ChoudhuryState",
    "FaultKind",
    "FaultSpec",
    "HeState",
    "ValveParams",
    "actuator_fault",
    "actuator_models",
    "choudhury_state",
    "choudhury_step",
    "fault_fraction_compiled",
    "fault_kind",
    "fault_kinds",
    "he_state",
    "he_step",
    "parse_fault",
    "quantise",
    "register_actuator_model",
    "register_fault_kind",
    "simulate",
    "step",
    "step_compiled",
    "stiction_response",
]
