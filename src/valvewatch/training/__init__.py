"""Training: Levenberg-Marquardt and the cross-validation rule that picks the model size.

Nothing here knows the NARX network: the optimiser minimises any residual
callback ``fun(x, jac) -> (r, J)`` (the model's is
:class:`valvewatch.model.OutputError`), and the rule picks a size from a curve
of (size, training error, validation error) points.
"""

from ._cv import CVPoint, choose_n_sigmoids
from ._lm import LMResult, ResidualFn, levenberg_marquardt

__all__ = [
    "CVPoint",
    "LMResult",
    "ResidualFn",
    "choose_n_sigmoids",
    "levenberg_marquardt",
]
