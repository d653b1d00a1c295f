"""What a reader found in a file: the :class:`ReadReport` attached to every :class:`Dataset`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["ReadReport"]


@dataclass(frozen=True)
class ReadReport:
    """Summary of how a file became a :class:`~valvewatch.data.Dataset`.

    Parameters
    ----------
    source : str
        The file.
    file_format : str
        The name of the file's format, as the reader that read it gives it
        (:attr:`RawTable.file_format`).
    layout : str
        ``"wide"`` (one column per signal) or ``"long"`` (tag, time, value rows).
    rows : int
        Data rows (or MATLAB samples) in the file, blank lines excluded.
    samples : int
        Samples in the record after cleaning and resampling.
    dt : float
        Sample time of the record, s.
    dt_source : str
        Where ``dt`` came from: ``"given"`` or ``"median time step"``.
    resampled : bool
        True if the samples lie on a new time grid (irregular time stamps, missing
        values filled, or a ``dt`` different from the file's); False if they are the
        file's own rows.
    resample_policy : str
        ``"linear"`` or ``"previous"``: how values between two samples were found.
    max_gap_s : float
        Longest step between two valid samples that is bridged; longer ones end a
        segment.
    filled : int
        Samples of the record that are not an exact sample of the file (bridged).
    duplicates : int
        Rows whose time stamp repeats an earlier one.
    duplicate_policy : str
        What was done with them: ``"last"``, ``"first"`` or ``"mean"``.
    missing : dict of str to int
        Per signal column, the cells read as missing (empty, NaN or a status text).
    status_counts : dict of str to int
        Per missing text (``"empty"``, ``"Bad"``, ``"I/O Timeout"``, ...), how many cells.
    rows_without_time : int
        Rows dropped because their time cell is empty.
    gaps : tuple of (float, float)
        Time (s) of the last sample before and the first after each gap that splits the
        record.
    segments : tuple of (int, int)
        The record's segments, as in :attr:`Dataset.segments`.
    time_start : str or None
        The first time stamp as ISO 8601 text when the file has date-time stamps
        (with the offset when it had one); ``time_s`` counts seconds from it.
    time_kind : str
        ``"seconds"``, ``"datetime"``, ``"datetime-utc"`` (had a time zone) or ``"index"``
        (no time column; samples are ``k * dt``).
    columns : dict of str to str
        The column each role was read from: ``{"input": ..., "output": ..., "time": ...}``.
    units : dict of str to str
        Unit of each role as declared or read from the header.
    delimiter, decimal : str or None
        What was used to split a text file.
    header_line : int or None
        1-based line of the header in a text file.
    skipped_lines : tuple of int
        1-based lines between the header and the data that were skipped (units,
        descriptions).
    notes : tuple of str
        Anything else worth knowing.
    time_first_s : float or None
        Time of the record's first sample as read, s (on the axis of ``time_s``), before
        any selection of a part of it (``start``/``end``): sample indices in the whole
        record count grid steps from it.
    """

    source: str
    file_format: str
    layout: str = "wide"
    rows: int = 0
    samples: int = 0
    dt: float = 0.0
    dt_source: str = "given"
    resampled: bool = False
    resample_policy: str = "linear"
    max_gap_s: float = 0.0
    filled: int = 0
    duplicates: int = 0
    duplicate_policy: str = "last"
    missing: dict[str, int] = field(default_factory=dict)
    status_counts: dict[str, int] = field(default_factory=dict)
    rows_without_time: int = 0
    gaps: tuple[tuple[float, float], ...] = ()
    segments: tuple[tuple[int, int], ...] = ()
    time_start: str | None = None
    time_kind: str = "index"
    columns: dict[str, str] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    delimiter: str | None = None
    decimal: str | None = None
    header_line: int | None = None
    skipped_lines: tuple[int, ...] = ()
    notes: tuple[str, ...] = ()
    time_first_s: float | None = None

    @property
    def n_missing(self) -> int:
        """Cells read as missing over the signal columns."""
        return int(sum(self.missing.values()))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary."""
        return {
            "source": self.source,
            "format": self.file_format,
            "layout": self.layout,
            "rows": self.rows,
            "samples": self.samples,
            "dt_s": self.dt,
            "dt_source": self.dt_source,
            "resampled": self.resampled,
            "resample_policy": self.resample_policy,
            "max_gap_s": self.max_gap_s,
            "filled_samples": self.filled,
            "duplicates": self.duplicates,
            "duplicate_policy": self.duplicate_policy,
            "missing": dict(self.missing),
            "status_counts": dict(self.status_counts),
            "rows_without_time": self.rows_without_time,
            "gaps_s": [list(g) for g in self.gaps],
            "segments": [list(s) for s in self.segments],
            "time_start": self.time_start,
            "time_kind": self.time_kind,
            "columns": dict(self.columns),
            "units": dict(self.units),
            "delimiter": self.delimiter,
            "decimal": self.decimal,
            "header_line": self.header_line,
            "skipped_lines": list(self.skipped_lines),
            "notes": list(self.notes),
            "time_first_s": self.time_first_s,
        }
