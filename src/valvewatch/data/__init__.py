"""Valve records: the :class:`Dataset` type and its file readers and writers; control-loop
records (:class:`LoopRecord`, :func:`read_loop`)."""

from ._build import RANGE_TOLERANCE
from ._columns import UNIT_RANGES
from ._dataset import Dataset, Mapping, release_reader_memory
from ._extra import ExtraSignals, extra_input_signals
from ._io import (
    DEFAULT_INPUT,
    DEFAULT_INPUT_RANGE,
    DEFAULT_MAX_GAP_SAMPLES,
    DEFAULT_OUTPUT,
    DEFAULT_OUTPUT_RANGE,
    DEFAULT_TIME,
    LAYOUTS,
    read_dataset,
    read_raw_table,
    read_table,
    write_dataset,
    write_table,
)
from ._join import join_records
from ._loop import AUTO_MODES, INTEGRATING_LOOP_TYPES, LOOP_TYPES, LoopRecord, loop_type_of_tag
from ._loop_read import read_loop
from ._mat import CHANNELS as MAT_CHANNELS
from ._missing import MISSING_TOKENS, STATUS_TEXTS
from ._options import ReadOptions, read_options
from ._report import ReadReport
from ._summary import record_summary
from ._time import DUPLICATE_POLICIES, RESAMPLE_POLICIES, resample_one

__all__ = [
    "AUTO_MODES",
    "DEFAULT_INPUT",
    "DEFAULT_INPUT_RANGE",
    "DEFAULT_MAX_GAP_SAMPLES",
    "DEFAULT_OUTPUT",
    "DEFAULT_OUTPUT_RANGE",
    "DEFAULT_TIME",
    "DUPLICATE_POLICIES",
    "INTEGRATING_LOOP_TYPES",
    "LAYOUTS",
    "LOOP_TYPES",
    "MAT_CHANNELS",
    "MISSING_TOKENS",
    "RANGE_TOLERANCE",
    "RESAMPLE_POLICIES",
    "STATUS_TEXTS",
    "UNIT_RANGES",
    "Dataset",
    "ExtraSignals",
    "LoopRecord",
    "Mapping",
    "ReadOptions",
    "ReadReport",
    "extra_input_signals",
    "join_records",
    "loop_type_of_tag",
    "read_dataset",
    "read_loop",
    "read_options",
    "read_raw_table",
    "read_table",
    "record_summary",
    "release_reader_memory",
    "resample_one",
    "write_dataset",
    "write_table",
]
