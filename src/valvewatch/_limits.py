"""Limits that keep memory bounded by the data: requests beyond them are refused up front.

A record, a simulation or an experiment is held in memory whole (several float64 arrays of
its length), so a request for a billion samples would exhaust memory with a traceback
rather than fail cleanly. Every command checks what it is asked to build against these
limits before it allocates anything, and says which option asked for too much.

MAX_SAMPLES
    Samples of one record, read, resampled or simulated: 20 million (23 days at 0.1 s,
    231 days at 1 s; about 160 MB per signal array). A text table is parsed whole, so
    before parsing its rows are estimated from its size and the line breaks of three
    sampled blocks (head, middle, end; ``valvewatch.data._size``): a file of more than 1.1
    times this many rows is refused up front (nearer the limit the exact count decides), and
    a Parquet file's row count is read from its footer. Split a longer file.
An experiment of ``n`` trials of ``m`` samples each holds ``n * m`` samples: the same
limit applies to that product (with 160-sample trials after 50 warm-up samples, up to
95 238 trials per option).
MAX_LINE_BYTES, MAX_FIELDS
    A text file's first line may not be longer than 1 MiB nor hold more than 10 000
    fields: a data file with more is not a record (a 100 MB file on one line, a
    delimiter that is not one). The same bound holds for any stretch without a line break
    in the sampled blocks: a sparse or preallocated file whose tail is zero bytes is refused
    before it is read.
"""

from __future__ import annotations

from ._errors import ParameterError

__all__ = [
    "MAX_FIELDS",
    "MAX_LINE_BYTES",
    "MAX_SAMPLES",
    "check_sample_count",
    "check_trials",
]

MAX_SAMPLES = 20_000_000
MAX_LINE_BYTES = 1 << 20
MAX_FIELDS = 10_000


def check_sample_count(n: float, option: str, what: str = "samples") -> None:
    """A :class:`ParameterError` naming ``option`` when ``n`` exceeds :data:`MAX_SAMPLES`."""
    limit = MAX_SAMPLES
    if not n <= limit:
        raise ParameterError(
            f"{option}: {n:.4g} {what} is more than the {limit:,} samples a record may hold "
            "in memory (valvewatch._limits.MAX_SAMPLES); ask for fewer",
        )


def check_trials(n_trials: int, samples_per_trial: int, option: str) -> None:
    """A :class:`ParameterError` naming ``option`` when ``n_trials`` trials of
    ``samples_per_trial`` samples exceed :data:`MAX_SAMPLES` samples."""
    limit = MAX_SAMPLES
    if n_trials * samples_per_trial > limit:
        most = limit // max(samples_per_trial, 1)
        raise ParameterError(
            f"{option} {n_trials}: {n_trials:,} trials of {samples_per_trial} samples are more "
            f"than the {limit:,} samples an experiment may hold in memory "
            f"(valvewatch._limits.MAX_SAMPLES); at most {most:,} trials",
        )
