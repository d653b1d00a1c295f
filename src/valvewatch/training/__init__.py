"""Training of the predictor: Levenberg-Marquardt, Jacobians through time, cross-validation."""

from ._cv import CVPoint, choose_n_sigmoids
from ._lm import LMResult, levenberg_marquardt
from ._through_time import OutputError, Scaling

__all__ = [
    "CVPoint",
    "LMResult",
    "OutputError",
    "Scaling",
    "choose_n_sigmoids",
    "levenberg_marquardt",
]
