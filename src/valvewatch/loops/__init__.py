"""Control loops without a valve position: oscillation, stiction and valve health from OP and PV.

:func:`check_loop` judges one :class:`~valvewatch.data.LoopRecord`: whether and how the
loop oscillates (Thornhill's regularity), whether its valve sticks (Horch's
cross-correlation test and its level-loop variant, He's curve fit, Choudhury's
bicoherence test, a Hammerstein sticking-valve fit; one combined verdict with a
probability, or "cannot tell"), the stiction's size and slip jump with an interval, and
the valve's travel, reversals, time at the limits and in manual. :func:`check_loops`
also says which loops share an oscillation. See docs/loops.md.
"""

from ._bicoherence import bicoherence_test, nonlinearity_indices
from ._check import LoopCheck, check_loop, check_loops
from ._curve_fit import he_curve_fit
from ._hammerstein import HammersteinFit, fit_hammerstein, hammerstein_test
from ._health import ValveHealth, count_reversals, valve_health
from ._horch import horch_phase, horch_test
from ._oscillation import Oscillation, oscillation, psci, shared_oscillations
from ._plot import plot_loop_check
from ._prepare import MIN_SAMPLES, LoopSignals, loop_signals
from ._result import CANNOT_TELL, NO_STICTION, STICTION, VERDICTS, MethodResult
from ._simulated import SimulatedCase, simulated_case, simulated_cases, stiction_actuator
from ._tuning import balanced_accuracy, leave_one_loop_out, tune_thresholds, verdicts_with
from ._verdict import METHOD_WEIGHTS, Thresholds, Verdict

__all__ = [
    "CANNOT_TELL",
    "METHOD_WEIGHTS",
    "MIN_SAMPLES",
    "NO_STICTION",
    "STICTION",
    "VERDICTS",
    "HammersteinFit",
    "LoopCheck",
    "LoopSignals",
    "MethodResult",
    "Oscillation",
    "SimulatedCase",
    "Thresholds",
    "ValveHealth",
    "Verdict",
    "balanced_accuracy",
    "bicoherence_test",
    "check_loop",
    "check_loops",
    "count_reversals",
    "fit_hammerstein",
    "hammerstein_test",
    "he_curve_fit",
    "horch_phase",
    "horch_test",
    "leave_one_loop_out",
    "loop_signals",
    "nonlinearity_indices",
    "oscillation",
    "plot_loop_check",
    "psci",
    "shared_oscillations",
    "simulated_case",
    "simulated_cases",
    "stiction_actuator",
    "tune_thresholds",
    "valve_health",
    "verdicts_with",
]
