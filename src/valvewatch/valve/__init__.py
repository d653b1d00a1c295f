"""The paper's first-principles pneumatic valve (Appendix A) and its faults."""

from ._params import FAULT_KINDS, FaultSpec, ValveParams
from ._simulator import quantise, simulate, step

__all__ = ["FAULT_KINDS", "FaultSpec", "ValveParams", "quantise", "simulate", "step"]
