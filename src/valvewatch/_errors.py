"""The one exception family of valvewatch.

Every error that a caller can cause derives from :class:`ValvewatchError`.
Subclasses that describe bad values also derive from :class:`ValueError`, so
code that already catches ``ValueError`` keeps working; :class:`OutputError`
(an output file that cannot be written) also derives from :class:`OSError`.

Messages name the Python parameter they are about (``input_range``, ``dt``);
an error records those names in :attr:`ValvewatchError.params`, so that a
front end such as the command line can say its own option names instead.
"""

from __future__ import annotations

import errno as _errno
import os

__all__ = [
    "DataError",
    "ModelFileError",
    "NotFittedError",
    "OutputError",
    "ParameterError",
    "ValvewatchError",
]


class ValvewatchError(Exception):
    """Base class of every error raised on purpose by valvewatch.

    Parameters
    ----------
    message : str
        One line that says what is wrong and, where it applies, how to fix it.
    params : tuple of str, optional
        The Python parameters the message names, as they are spelled in it.

    Attributes
    ----------
    names_parameters : bool
        Whether the names in the message are Python parameters, which a front end
        may say as its own options. False for a message about the keys of a file the
        user wrote (a configuration file), whose names must stay as they are spelled.
    """

    names_parameters: bool = True

    def __init__(self, *args: object, params: tuple[str, ...] = ()) -> None:
        super().__init__(*args)
        self.params = tuple(params)


class ParameterError(ValvewatchError, ValueError):
    """A parameter or option has a value outside what it accepts."""


class DataError(ValvewatchError, ValueError):
    """A data file or array cannot be used: missing column, bad value, bad time axis."""


class ModelFileError(ValvewatchError, ValueError):
    """A model file is missing, malformed, of another format version or inconsistent."""


class NotFittedError(ValvewatchError, AttributeError):
    """An estimator was used before ``fit`` was called."""


class OutputError(ValvewatchError, OSError):
    """An output file cannot be written (read-only file system, disk full, no folder ...).

    ``errno`` is that of the operating system's error, when there was one.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def output_error(path: str | os.PathLike[str], exc: OSError) -> OutputError:
    """One line naming ``path`` for the operating-system error ``exc`` raised writing it.

    Examples
    --------
    >>> str(output_error("out.csv", OSError(28, "No space left on device")))
    'out.csv: cannot be written (no space left on the device)'
    """
    reason = exc.strerror or str(exc) or type(exc).__name__
    if exc.errno == _errno.EROFS:
        reason = "read-only file system"
    elif exc.errno == _errno.ENOSPC:
        reason = "no space left on the device"
    elif exc.errno == _errno.ENAMETOOLONG:
        reason = "file name too long"
    elif exc.errno in (_errno.EACCES, _errno.EPERM):
        reason = "permission denied"
    elif exc.errno == _errno.ENOENT:
        reason = "its folder does not exist"
    err = OutputError(f"{os.fspath(path)}: cannot be written ({reason})")
    err.errno = exc.errno
    return err


def check_param(owner: str, name: str, ok: bool, expected: str, got: object) -> None:
    """Raise :class:`ParameterError` in the one template used across the package.

    Examples
    --------
    >>> check_param("ValveParams", "stroke_time_s", True, "a positive number", 2.0)
    """
    if not ok:
        raise ParameterError(
            f"The '{name}' parameter of {owner} must be {expected}. Got {got!r} instead.",
            params=(name,),
        )
