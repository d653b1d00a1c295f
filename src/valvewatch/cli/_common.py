"""Pieces shared by the commands: one-line usage errors, data-file options, output files.

The helpers live in :mod:`._args` (usage errors, option value types),
:mod:`._data_options` (reading a record), :mod:`._flags` (parameter names as options) and
:mod:`._output` (output files, progress); this module re-exports them for the
commands.
"""

from __future__ import annotations

from ._args import (
    UsageError,
    VWArgumentParser,
    delimiter_text,
    even_int,
    finite_float,
    fraction,
    nonneg_float,
    nonneg_int,
    open_fraction,
    positive_float,
    positive_int,
    text_list,
    value_range,
)
from ._data_options import (
    DT_HELP,
    GIVEN,
    MODEL_DEFAULTS_HELP,
    READ_DEFAULTS,
    UNITS,
    GivenStore,
    add_data_options,
    load_record,
    mapped_options,
    read_options,
)
from ._flags import FLAG_NAMES, flag_message, flag_of
from ._output import check_output_path, info

__all__ = [
    "DT_HELP",
    "FLAG_NAMES",
    "GIVEN",
    "MODEL_DEFAULTS_HELP",
    "READ_DEFAULTS",
    "UNITS",
    "GivenStore",
    "UsageError",
    "VWArgumentParser",
    "add_data_options",
    "check_output_path",
    "delimiter_text",
    "even_int",
    "finite_float",
    "flag_message",
    "flag_of",
    "fraction",
    "info",
    "load_record",
    "mapped_options",
    "nonneg_float",
    "nonneg_int",
    "open_fraction",
    "positive_float",
    "positive_int",
    "read_options",
    "text_list",
    "value_range",
]


def ne107_label(key: object) -> str:
    """NE 107's own name for a stored status key (``"maintenance_required"`` ->
    ``"Maintenance required"``), as the monitor and the dashboard print it."""
    from ..ne107 import NE107

    try:
        return NE107[str(key).upper()].label
    except KeyError:
        return str(key)
