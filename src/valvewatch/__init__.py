"""valvewatch: fault detection for pneumatic control-valve actuators.

A neural predictor trained on a healthy valve runs in parallel with the real
one; the energies of input, output and residual over short windows say whether
the valve still behaves like a healthy one.
"""

from ._errors import (
    DataError,
    ModelFileError,
    NotFittedError,
    ParameterError,
    ValvewatchError,
)


def __getattr__(name: str) -> str:
    """``__version__``, read from the installed package's metadata when first asked for.

    ``importlib.metadata`` takes longer to import than a short command takes to run,
    so it is not imported with the package.
    """
    if name != "__version__":
        raise AttributeError(f"module 'valvewatch' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version("valvewatch")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        found = "0.0.0"
    globals()["__version__"] = found
    return found


__all__ = [
    "DataError",
    "ModelFileError",
    "NotFittedError",
    "ParameterError",
    "ValvewatchError",
    "__version__",
]
