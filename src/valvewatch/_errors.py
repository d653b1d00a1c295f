"""The one exception family of valvewatch.

Every error that a caller can cause derives from :class:`ValvewatchError`.
Subclasses that describe bad values also derive from :class:`ValueError`, so
code that already catches ``ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "DataError",
    "ModelFileError",
    "NotFittedError",
    "ParameterError",
    "ValvewatchError",
]


class ValvewatchError(Exception):
    """Base class of every error raised on purpose by valvewatch."""


class ParameterError(ValvewatchError, ValueError):
    """A parameter or option has a value outside what it accepts."""


class DataError(ValvewatchError, ValueError):
    """A data file or array cannot be used: missing column, bad value, bad time axis."""


class ModelFileError(ValvewatchError, ValueError):
    """A model file is missing, malformed, of another format version or inconsistent."""


class NotFittedError(ValvewatchError, AttributeError):
    """An estimator was used before ``fit`` was called."""


def check_param(owner: str, name: str, ok: bool, expected: str, got: object) -> None:
    """Raise :class:`ParameterError` in the one template used across the package.

    Examples
    --------
    >>> check_param("ValveParams", "stroke_time_s", True, "a positive number", 2.0)
    """
    if not ok:
        raise ParameterError(
            f"The '{name}' parameter of {owner} must be {expected}. Got {got!r} instead."
        )
