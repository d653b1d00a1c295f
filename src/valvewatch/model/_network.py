"""The synthesis network: one linear neuron plus ``N`` sigmoid units, run as a recurrence.

The network, its parameter layout and its compiled recurrence (with the
forward sensitivities used in training) live in
:mod:`valvewatch.training._recurrence`; this module gives them their model-side names.
"""

from ..training._recurrence import Orders, forward, free_run_batch, n_params, output_slopes

__all__ = ["Orders", "forward", "free_run_batch", "n_params", "output_slopes"]
