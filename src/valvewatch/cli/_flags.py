"""Library parameter names said as the command-line options that set them."""

from __future__ import annotations

import re
from dataclasses import fields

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


def flag_message(exc: BaseException) -> str:
    """The library's message with each Python parameter it names said as its option.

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
    names = set(getattr(exc, "params", ())) | {n for n in _DISTINCT if n in text}
    names |= {n for n in _FIELDS if f"{n}=" in text}
    for name in sorted(names, key=len, reverse=True):
        flag, n = flag_of(name), re.escape(name)
        text = re.sub(rf"The '{n}' parameter of \w+", flag, text)
        text = re.sub(rf"(?<![\w'-]){n}=\(LO, HI\)", f"{flag} LO,HI", text)
        text = re.sub(rf"(?<![\w'-]){n}=(?=[^\s=])", f"{flag} ", text)
        text = re.sub(rf"(?<![\w'-]){n}(?![\w'=-])", flag, text)
    return text
