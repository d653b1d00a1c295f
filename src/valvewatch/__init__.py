"""valvewatch: fault detection for pneumatic control-valve actuators.

A neural predictor trained on a healthy valve runs in parallel with the real
one; the energies of input, output and residual over short windows say whether
the valve still behaves like a healthy one.
"""

from importlib.metadata import PackageNotFoundError, version

from ._errors import (
    DataError,
    ModelFileError,
    NotFittedError,
    ParameterError,
    ValvewatchError,
)

try:
    __version__ = version("valvewatch")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = [
    "DataError",
    "ModelFileError",
    "NotFittedError",
    "ParameterError",
    "ValvewatchError",
    "__version__",
]
