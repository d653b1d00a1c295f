"""The one record type for simulated and measured valve data."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._report import ReadReport

__all__ = ["Dataset", "Mapping", "release_reader_memory"]


@dataclass(frozen=True)
class Mapping:
    """A linear map between engineering units and the model's normalised 0..1 range.

    ``low`` maps to 0 and ``high`` to 1. ``low > high`` is allowed: it reverses
    the signal (a fail-open valve reported as % closing, for example).
    """

    low: float
    high: float
    unit: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low != self.high):
            raise DataError(
                f"a range must be two different finite numbers LO,HI. Got {self.low},{self.high}."
            )

    def normalise(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.subtract(np.asarray(x, dtype=np.float64), self.low)
        out /= self.high - self.low  # in place: one new array for a long record, not two
        return out

    def denormalise(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.low + np.asarray(z, dtype=np.float64) * (self.high - self.low)

    def describe(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.low:g}..{self.high:g}{unit}"

    def to_dict(self) -> dict[str, float | str]:
        """``{"low", "high", "unit"}``, as a model's training notes keep it."""
        return {"low": float(self.low), "high": float(self.high), "unit": str(self.unit)}


@dataclass(frozen=True, eq=False)
class Dataset:
    """Input and output of one valve record, sampled at a fixed ``dt``.

    Parameters
    ----------
    u : ndarray of shape (n_samples,)
        Valve input, normalised 0..1 over ``input_map``.
    y : ndarray of shape (n_samples,) or None
        Stem position, normalised 0..1 over ``output_map``; ``None`` for a
        record that has only an input (for example to drive the simulator).
    dt : float
        Sample time, s.
    input_name, output_name : str
        Column names the signals came from (or will be written as).
    input_map, output_map : Mapping
        How engineering units map to the normalised signals.
    time_s : ndarray of shape (n_samples,), optional
        Time of each sample, s; by default ``k * dt``.
    segments : tuple of (start, stop)
        Contiguous stretches of the record (half-open sample ranges) that may be
        processed as one; a gap in the source data ends a segment. By default
        the whole record is one segment.
    source : str, optional
        File the record was read from, for messages.
    extra : dict of str to ndarray
        Other columns of the file, aligned with the samples.
    report : ReadReport, optional
        What the reader found (missing values, gaps, resampling); set by
        :func:`~valvewatch.data.read_dataset`.
    """

    u: NDArray[np.float64]
    y: NDArray[np.float64] | None
    dt: float
    input_name: str = "pressure_kpa"
    output_name: str = "position"
    input_map: Mapping = field(default_factory=lambda: Mapping(20.0, 100.0, "kPa"))
    output_map: Mapping = field(default_factory=lambda: Mapping(0.0, 1.0, "fraction"))
    time_s: NDArray[np.float64] | None = None
    segments: tuple[tuple[int, int], ...] = ()
    source: str | None = None
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    report: ReadReport | None = None

    def __post_init__(self) -> None:
        u = np.ascontiguousarray(self.u, dtype=np.float64)
        if u.ndim != 1 or u.size == 0:
            raise DataError(f"{self._where()}input must be a non-empty 1-D signal; got {u.shape}")
        object.__setattr__(self, "u", u)
        if self.y is not None:
            y = np.ascontiguousarray(self.y, dtype=np.float64)
            if y.shape != u.shape:
                raise DataError(
                    f"{self._where()}input and output lengths differ ({u.size} and {y.size})"
                )
            object.__setattr__(self, "y", y)
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise DataError(f"{self._where()}sample time dt must be positive; got {self.dt!r}")
        if self.time_s is None:
            object.__setattr__(self, "time_s", np.arange(u.size) * float(self.dt))
        else:
            t = np.ascontiguousarray(self.time_s, dtype=np.float64)
            if t.shape != u.shape:
                raise DataError(f"{self._where()}time and signal lengths differ")
            object.__setattr__(self, "time_s", t)
        if not self.segments:
            object.__setattr__(self, "segments", ((0, u.size),))
        for a, b in self.segments:
            if not (0 <= a < b <= u.size):
                raise DataError(f"{self._where()}segment ({a}, {b}) is outside the record")

    def _where(self) -> str:
        return f"{self.source}: " if self.source else ""

    @property
    def n_samples(self) -> int:
        return int(self.u.size)

    @property
    def input_eng(self) -> NDArray[np.float64]:
        """Input in engineering units."""
        return self.input_map.denormalise(self.u)

    @property
    def output_eng(self) -> NDArray[np.float64]:
        """Output in engineering units."""
        if self.y is None:
            raise DataError(f"{self._where()}the record has no output signal")
        return self.output_map.denormalise(self.y)

    def require_output(self) -> NDArray[np.float64]:
        """The normalised output, or a :class:`DataError` naming the missing column."""
        if self.y is None:
            raise DataError(f"{self._where()}no output column '{self.output_name}'")
        return self.y

    def slice(self, start: int, stop: int) -> Dataset:
        """The samples ``start:stop`` as a new record (one segment)."""
        if not (0 <= start < stop <= self.n_samples):
            raise DataError(
                f"{self._where()}cannot take samples {start}:{stop} of {self.n_samples}"
            )
        return self.take(start, stop, ((0, stop - start),))

    def segments_in(self, start: int, stop: int, min_len: int = 1) -> tuple[tuple[int, int], ...]:
        """The segments clipped to the samples ``start:stop``, counted from ``start``;
        pieces shorter than ``min_len`` samples are dropped."""
        out = []
        for a, b in self.segments:
            a2, b2 = max(a, start), min(b, stop)
            if b2 - a2 >= max(min_len, 1):
                out.append((a2 - start, b2 - start))
        return tuple(out)

    def take(
        self, start: int, stop: int, segments: tuple[tuple[int, int], ...] | None = None
    ) -> Dataset:
        """The samples ``start:stop`` with ``segments`` (counted from ``start``; by
        default the record's segments clipped to the range)."""
        assert self.time_s is not None
        segs = self.segments_in(start, stop) if segments is None else segments
        return Dataset(
            u=self.u[start:stop],
            y=None if self.y is None else self.y[start:stop],
            dt=self.dt,
            input_name=self.input_name,
            output_name=self.output_name,
            input_map=self.input_map,
            output_map=self.output_map,
            time_s=self.time_s[start:stop],
            segments=segs,
            source=self.source,
            extra={k: v[start:stop] for k, v in self.extra.items()},
            report=self.report,
        )

    def signals_only(self) -> Dataset:
        """The record without the file's other columns (``extra``), with a time axis of
        its own: once a long record's signals exist, this is all that detection needs,
        and the file's table (which those columns, and a time axis read from it, are
        views into) can be freed (then :func:`release_reader_memory`)."""
        t = self.time_s
        if t is not None and t.base is not None:
            t = t.copy()
        return replace(self, extra={}, time_s=t)

    def hold_out(self, fraction: float, min_len: int) -> tuple[Dataset, Dataset]:
        """The training part and the held-out last ``fraction`` of the samples, each with
        its segments (pieces under ``min_len`` samples dropped).

        Raises
        ------
        DataError
            If either part keeps no segment.
        """
        cut = self.n_samples - round(fraction * self.n_samples)
        tr, va = self.segments_in(0, cut, min_len), self.segments_in(cut, self.n_samples, min_len)
        if not tr or not va:
            raise DataError(
                f"{self.source or 'record'}: {self.n_samples} samples are too few to hold out "
                f"{100 * fraction:g} % for validation"
            )
        return self.take(0, cut, tr), self.take(cut, self.n_samples, va)

    def pieces(self, min_len: int) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
        """Input and output of every segment of at least ``min_len`` samples, for a fit.

        Raises
        ------
        DataError
            If the record has no output, or no segment is long enough.
        """
        y = self.require_output()
        keep = [(a, b) for a, b in self.segments if b - a >= min_len]
        if not keep:
            raise DataError(
                f"{self.source or 'record'}: no contiguous segment has the {min_len} samples "
                "the model needs"
            )
        return [self.u[a:b] for a, b in keep], [y[a:b] for a, b in keep]

    def iter_segments(self) -> list[Dataset]:
        """Each contiguous segment as its own record."""
        if self.segments == ((0, self.n_samples),):
            return [self]
        return [self.slice(a, b) for a, b in self.segments]

    def between(self, start_s: float | None = None, end_s: float | None = None) -> Dataset:
        """The samples whose time lies in ``[start_s, end_s)``, in seconds from the first sample.

        The segments are kept (clipped to the selection), so a gap inside the
        selection still splits it. ``None`` leaves that side open.
        """
        assert self.time_s is not None
        rel = self.time_s - self.time_s[0]
        # a hair of tolerance so that "1800" selects the sample stamped 1800.0000000001
        tol = 1e-9 * max(float(self.dt), 1.0)
        lo = 0 if start_s is None else int(np.searchsorted(rel, start_s - tol, side="left"))
        hi = self.n_samples if end_s is None else int(np.searchsorted(rel, end_s - tol, "left"))
        if start_s is not None and end_s is not None and end_s <= start_s:
            raise DataError(
                f"{self._where()}the selection end ({end_s:g} s) is not after its start"
            )
        if hi <= lo:
            span = f"{rel[-1]:g} s" if self.n_samples > 1 else "a single sample"
            raise DataError(
                f"{self._where()}no samples between {start_s or 0:g} s and "
                f"{'the end' if end_s is None else f'{end_s:g} s'} (the record spans {span})"
            )
        segs = self.segments_in(lo, hi)
        if not segs:
            raise DataError(f"{self._where()}the selection holds no valid samples")
        return self.take(lo, hi, segs)


def release_reader_memory() -> None:
    """Give back to the system the memory the Parquet reader (pyarrow) freed but keeps
    for reuse, when it has been used: after a long record's table is gone, that is as
    much as the table itself, and nothing else in the process would reuse it."""
    pa = sys.modules.get("pyarrow")
    if pa is not None:
        pa.default_memory_pool().release_unused()
