"""The one exception family of valvewatch.

Every error that a caller can cause derives from :class:`ValvewatchError`.
Subclasses that describe bad values also derive from :class:`ValueError`, so
code that already catches ``ValueError`` keeps working; :class:`OutputError`
(an output file that cannot be written) also derives from :class:`OSError`.

Messages name the Python parameter they are about (``input_range``, ``dt``);
an error records those names in :attr:`ValvewatchError.params`, so that a
front end such as the command line can say its own option names instead.

A bad parameter value is said in one template, "The 'alpha' parameter of Ridge must be
a number >= 0. Got -1 instead.": :class:`ParameterError` built from ``parameter``,
``expected`` and ``given`` (and the ``owner`` whose parameter it is) writes it and keeps
the three, so a front end can say the same with its own option name. The constraints
that say what a parameter accepts are in :mod:`valvewatch._validation`.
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


_NOTHING = object()


def _restore(
    cls: type[ValvewatchError], args: tuple[object, ...], state: dict[str, object]
) -> object:
    """An error rebuilt from its arguments and attributes (see ``__reduce__``)."""
    err = cls.__new__(cls, *args)
    err.args = args
    err.__dict__.update(state)
    return err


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

    def __reduce__(self) -> tuple[object, ...]:
        # Keep the attributes (params, a ParameterError's parts) across processes: a fleet
        # worker's error reaches the parent pickled.
        return (_restore, (type(self), self.args, dict(self.__dict__)))


def parameter_message(parameter: str, expected: str, shown: str, owner: str | None = None) -> str:
    """The one sentence for a bad parameter value.

    Examples
    --------
    >>> parameter_message("alpha", "a number >= 0", "-1", "Ridge")
    "The 'alpha' parameter of Ridge must be a number >= 0. Got -1 instead."
    """
    of = f" of {owner}" if owner else ""
    return f"The '{parameter}' parameter{of} must be {expected}. Got {shown} instead."


class ParameterError(ValvewatchError, ValueError):
    """A parameter or option has a value outside what it accepts.

    Built from its parts (``ParameterError(parameter="alpha", expected="a number >= 0",
    given=-1, owner="Ridge")``), it says them in :func:`parameter_message`'s template and
    keeps them; a front end names its own option for ``parameter``. ``shown`` replaces
    ``repr(given)`` in the sentence where the value is large (an array: its shape).
    Built from a message alone (``ParameterError("...")``), ``parameter`` is None.

    Attributes
    ----------
    parameter : str or None
        The parameter whose value is refused.
    expected : str or None
        What it accepts, in words ("a positive integer").
    given : object
        The value refused (None when the error was built from a message).
    shown : str or None
        How the sentence shows ``given``.
    owner : str or None
        Whose parameter it is (a class or function), when the sentence names it.
    """

    def __init__(
        self,
        *args: object,
        params: tuple[str, ...] = (),
        parameter: str | None = None,
        expected: str | None = None,
        given: object = _NOTHING,
        owner: str | None = None,
        shown: str | None = None,
    ) -> None:
        if parameter is not None:
            if expected is None or given is _NOTHING:
                raise TypeError("ParameterError(parameter=...) needs 'expected' and 'given'")
            shown = repr(given) if shown is None else shown
            if not args:
                args = (parameter_message(parameter, expected, shown, owner),)
            params = params or (parameter,)
        super().__init__(*args, params=params)
        self.parameter = parameter
        self.expected = expected
        self.given = None if given is _NOTHING else given
        self.shown = shown
        self.owner = owner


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
    """Raise :class:`ParameterError` for ``name`` of ``owner`` unless ``ok``.

    The constraints of :mod:`valvewatch._validation` say ``expected`` for the common
    cases; this is the one check for a test written in place.

    Examples
    --------
    >>> check_param("ValveParams", "stroke_time_s", True, "a positive number", 2.0)
    """
    if not ok:
        raise ParameterError(parameter=name, expected=expected, given=got, owner=owner)
