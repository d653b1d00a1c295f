"""Library parameter names said as the command-line options that set them.

A :class:`~valvewatch.ParameterError` built from its parts names its ``parameter``: the
command line says it as the option that sets it, from a table of parameter name to
option that the running command's argument parsers give (:func:`command_flags`: every
option's destination, and :data:`FLAG_NAMES` for the library names that differ from
it). An error built from a message alone (the sites not converted yet, in ``data``,
``detection``, ``diagnosis``, ``evaluation``, ``live``, ``fleet`` and ``web``) still has
its parameter names found in the text (:func:`flag_message`'s regular expressions).
"""

from __future__ import annotations

import argparse
import re
from dataclasses import fields

from .._errors import ParameterError
from ..data import (
    ReadOptions,
)

#: Python parameters whose command-line option is not the name with dashes.
FLAG_NAMES = {
    "n_sigmoids": "--sigmoids",
    "n_starts": "--starts",
    "n_average": "--average",
    "sigmoid_grid": "--sigmoid-grid",
    "rng": "--seed",
}


#: Parameter names that cannot be mistaken for words: mapped wherever a message has them.
_FIELDS = tuple(f.name for f in fields(ReadOptions))


_DISTINCT = tuple(n for n in _FIELDS if "_" in n)


def flag_of(name: str) -> str:
    """The command-line option of the Python parameter ``name``."""
    return FLAG_NAMES.get(name, "--" + name.replace("_", "-"))


def command_flags(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, str]:
    """Parameter name -> option, for the command ``args`` ran (``fleet train``: the main
    parser's, ``fleet``'s and ``train``'s options): each option's destination, and the
    library names of :data:`FLAG_NAMES` whose option the command has."""
    table: dict[str, str] = {}
    current: argparse.ArgumentParser | None = parser
    while current is not None:
        child = None
        for action in current._actions:
            if isinstance(action, argparse._SubParsersAction):
                child = action.choices.get(getattr(args, action.dest, None) or "")
            longs = [o for o in action.option_strings if o.startswith("--")]
            if longs and action.dest != argparse.SUPPRESS:
                table[action.dest] = longs[0]
        current = child
    flags = set(table.values())
    table.update({name: flag for name, flag in FLAG_NAMES.items() if flag in flags})
    return table


def flag_message(exc: BaseException, flags: dict[str, str] | None = None) -> str:
    """The library's message with each Python parameter it names said as its option.

    A :class:`~valvewatch.ParameterError` built from its parts whose ``parameter`` is in
    ``flags`` (:func:`command_flags`) is said as ``--flag must be EXPECTED. Got GIVEN
    instead.``; one whose parameter no option of the command sets keeps its sentence.
    Other errors go through the regular expressions below.

    The parameters are those the error lists in ``params``, the data-layout names
    (``input_range``, ``time_col`` ...) wherever they stand unquoted, and any
    data-layout name written as ``name=``: ``The 'dt'
    parameter of ReadOptions`` becomes ``--dt``, ``input_range=(LO, HI)`` becomes
    ``--input-range LO,HI``, ``dt=0.5`` becomes ``--dt 0.5``. Quoted text (a column
    name) is left alone, and so is a message whose names are not parameters
    (:attr:`~valvewatch.ValvewatchError.names_parameters`, a configuration file's keys).
    """
    text = str(exc)
    if not getattr(exc, "names_parameters", True):  # a configuration file's own keys
        return text
    if isinstance(exc, ParameterError) and exc.parameter is not None:
        flag = (flags or {}).get(exc.parameter)
        if flag is None:
            return text
        return f"{flag} must be {exc.expected}. Got {exc.shown} instead."
    names = set(getattr(exc, "params", ())) | {n for n in _DISTINCT if n in text}
    names |= {n for n in _FIELDS if f"{n}=" in text}
    for name in sorted(names, key=len, reverse=True):
        flag, n = flag_of(name), re.escape(name)
        text = re.sub(rf"The '{n}' parameter of \w+", flag, text)
        text = re.sub(rf"(?<![\w'-]){n}=\(LO, HI\)", f"{flag} LO,HI", text)
        text = re.sub(rf"(?<![\w'-]){n}=(?=[^\s=])", f"{flag} ", text)
        text = re.sub(rf"(?<![\w'-]){n}(?![\w'=-])", flag, text)
    return text
