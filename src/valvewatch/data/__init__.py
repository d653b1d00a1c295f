"""Valve records: the :class:`Dataset` type and its file readers and writers."""

from ._dataset import Dataset, Mapping, from_normalised, to_normalised
from ._io import (
    DEFAULT_INPUT,
    DEFAULT_OUTPUT,
    DEFAULT_TIME,
    read_dataset,
    read_table,
    write_dataset,
    write_table,
)

__all__ = [
    "DEFAULT_INPUT",
    "DEFAULT_OUTPUT",
    "DEFAULT_TIME",
    "Dataset",
    "Mapping",
    "from_normalised",
    "read_dataset",
    "read_table",
    "to_normalised",
    "write_dataset",
    "write_table",
]
