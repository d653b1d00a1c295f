"""Control-loop records: controller output, process variable, setpoint and mode.

A plant's historian keeps, for most valves, the loop around them rather than a stem
position: the controller output (OP, %), the process variable (PV, engineering units),
the setpoint (SP) and the controller's mode. A :class:`LoopRecord` holds them;
:func:`~valvewatch.data.read_loop` (``_loop_read``) reads one from any file the data
layer reads.

Columns are found by name when not given: ``MV``/``OP``/``OUT``/``CO`` for the OP,
``PV``/``MEAS`` for the PV, ``SP``/``SV``/``SETPOINT`` for the setpoint, ``MODE`` for the
mode and ``POSITION``/``POS``/``ZT`` for a valve position, each also as the last part of
a historian tag (``FIC101.MV``). Samples outside automatic mode are kept in the arrays
(for the time in manual) but not in :attr:`LoopRecord.segments`: a manual stretch splits
the record as a gap does, and nothing is bridged across it.

The loop type is given, or read from the ISA letters of the tag (``FIC`` flow, ``PIC``
and ``PDIC`` pressure, ``LIC`` level, ``TIC`` temperature, ``AIC`` composition).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError, ParameterError
from ._columns import matching_columns
from ._report import ReadReport
from ._table import RawTable
from ._time import runs

__all__ = [
    "AUTO_MODES",
    "INTEGRATING_LOOP_TYPES",
    "LOOP_ROLES",
    "LOOP_TYPES",
    "Column",
    "LoopRecord",
    "find_role",
    "loop_type_of_tag",
    "mode_flags",
    "required_role",
    "runs_of",
]

#: The loop types, and those whose process integrates (a level).
LOOP_TYPES: tuple[str, ...] = ("flow", "pressure", "level", "temperature", "composition")
INTEGRATING_LOOP_TYPES: frozenset[str] = frozenset({"level"})
#: The signals of a loop record, in the order they are read.
LOOP_ROLES: tuple[str, ...] = ("op", "pv", "sp", "mode", "position")
#: Mode values (compared ignoring case) that mean the loop is closed; any other is manual.
AUTO_MODES: tuple[str, ...] = ("1", "auto", "aut", "a", "cas", "cascade", "rcas", "ca")

_CANDIDATES: dict[str, tuple[str, ...]] = {
    "op": ("op", "mv", "out", "co", "output", "controller_output", "op_pct", "op [%]"),
    "pv": ("pv", "meas", "measurement", "process_value"),
    "sp": ("sp", "sv", "setpoint", "set_point"),
    "mode": ("mode", "md", "mode_status"),
    "position": ("position", "pos", "zt", "zi", "valve_position"),
}
_LETTER_TYPES = {"F": "flow", "P": "pressure", "L": "level", "T": "temperature", "A": "composition"}
_ISA = re.compile(r"([A-Z]{1,5})[-_]?\d")
Column = str | int


@dataclass(frozen=True, eq=False)
class LoopRecord:
    """One control loop's record, sampled at a fixed ``dt``.

    Parameters
    ----------
    op : ndarray of shape (n_samples,)
        Controller output, % (0..100 is the valve's span); in its own units when
        ``op_in_span`` is False.
    pv : ndarray of shape (n_samples,)
        Process variable, in its engineering unit :attr:`pv_unit`.
    dt : float
        Sample time, s.
    sp : ndarray of shape (n_samples,), optional
        Setpoint, in the PV's unit.
    auto : ndarray of bool, optional
        True where the controller was in automatic (closed loop); by default everywhere.
    position : ndarray of shape (n_samples,), optional
        Measured valve position, % of span, where the record has one.
    time_s : ndarray of shape (n_samples,), optional
        Time of each sample, s from the first; by default ``k * dt``.
    segments : tuple of (start, stop)
        Contiguous stretches in automatic (half-open sample ranges): a data gap or a
        stretch in manual ends one. By default the runs of ``auto``.
    tag, loop_type : str, optional
        The loop's tag and type (one of :data:`LOOP_TYPES`).
    loop_type_source : str
        ``"given"``, ``"tag"`` (read from the tag's letters) or ``""`` (unknown).
    pv_unit : str
        The PV's unit, when the file says it.
    source : str, optional
        The file, for messages.
    time_start : str, optional
        The first time stamp (ISO 8601) when the file has date-times.
    columns : dict of str to str
        The column (or tag) each signal was read from, by role (``"op"``, ``"pv"``, ...).
    report : ReadReport, optional
        What the reader found (missing values, repeated stamps, resampling, gaps).
    op_in_span : bool
        Whether the OP is in % of the valve's span (False: the file's OP lies beyond
        0..100 %, a cascade master's output for example, and is kept as recorded).
    """

    op: NDArray[np.float64]
    pv: NDArray[np.float64]
    dt: float
    sp: NDArray[np.float64] | None = None
    auto: NDArray[np.bool_] | None = None
    position: NDArray[np.float64] | None = None
    time_s: NDArray[np.float64] | None = None
    segments: tuple[tuple[int, int], ...] = ()
    tag: str | None = None
    loop_type: str | None = None
    loop_type_source: str = ""
    pv_unit: str = ""
    source: str | None = None
    time_start: str | None = None
    columns: dict[str, str] = field(default_factory=dict)
    report: ReadReport | None = None
    op_in_span: bool = True

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else ""
        op = np.ascontiguousarray(self.op, dtype=np.float64)
        if op.ndim != 1 or op.size == 0:
            raise DataError(f"{where}the OP must be a non-empty 1-D signal; got {op.shape}")
        object.__setattr__(self, "op", op)
        for name in ("pv", "sp", "position", "time_s"):
            v = getattr(self, name)
            if v is None:
                continue
            v = np.ascontiguousarray(v, dtype=np.float64)
            if v.shape != op.shape:
                raise DataError(f"{where}{name} has {v.size} samples, the OP {op.size}")
            if not np.all(np.isfinite(v)):
                raise DataError(f"{where}{name} has values that are not finite")
            object.__setattr__(self, name, v)
        if not np.all(np.isfinite(op)):
            raise DataError(f"{where}the OP has values that are not finite")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise DataError(f"{where}sample time dt must be positive; got {self.dt!r}")
        auto = np.ones(op.size, bool) if self.auto is None else np.asarray(self.auto, bool)
        if auto.shape != op.shape:
            raise DataError(f"{where}auto has {auto.size} samples, the OP {op.size}")
        object.__setattr__(self, "auto", auto)
        if self.time_s is None:
            object.__setattr__(self, "time_s", np.arange(op.size) * float(self.dt))
        if not self.segments:
            object.__setattr__(self, "segments", runs_of(auto))
        for a, b in self.segments:
            if not (0 <= a < b <= op.size) or not auto[a:b].all():
                raise DataError(f"{where}segment ({a}, {b}) is outside the record or not auto")
        if self.loop_type is not None and self.loop_type not in LOOP_TYPES:
            raise ParameterError(
                f"The 'loop_type' parameter of LoopRecord must be one of "
                f"{', '.join(LOOP_TYPES)}. Got {self.loop_type!r} instead.",
                params=("loop_type",),
            )

    @property
    def n_samples(self) -> int:
        return int(self.op.size)

    @property
    def integrating(self) -> bool:
        """True for a loop whose process integrates (a level loop)."""
        return self.loop_type in INTEGRATING_LOOP_TYPES

    @property
    def manual_samples(self) -> int:
        """Samples the controller was not in automatic."""
        assert self.auto is not None
        return int(self.auto.size - np.count_nonzero(self.auto))

    def longest_segment(self) -> tuple[int, int] | None:
        """The longest stretch in automatic, or None when the loop never was."""
        if not self.segments:
            return None
        return max(self.segments, key=lambda s: (s[1] - s[0], -s[0]))

    def take(self, start: int, stop: int) -> LoopRecord:
        """The samples ``start:stop`` (one stretch in automatic) as a record of their own."""
        assert self.auto is not None
        if not (0 <= start < stop <= self.n_samples and self.auto[start:stop].all()):
            raise DataError(f"cannot take samples {start}:{stop} as one stretch in automatic")
        return self.between_samples(start, stop, ((0, stop - start),))

    def between_samples(
        self, start: int, stop: int, segments: tuple[tuple[int, int], ...]
    ) -> LoopRecord:
        """The samples ``start:stop`` with ``segments`` (counted from ``start``)."""

        def cut(v: NDArray[Any] | None) -> NDArray[Any] | None:
            return None if v is None else v[start:stop]

        return LoopRecord(
            op=self.op[start:stop], pv=self.pv[start:stop], dt=self.dt, sp=cut(self.sp),
            auto=cut(self.auto), position=cut(self.position), time_s=cut(self.time_s),
            segments=segments, tag=self.tag, loop_type=self.loop_type,
            loop_type_source=self.loop_type_source, pv_unit=self.pv_unit, source=self.source,
            time_start=self.time_start, columns=dict(self.columns), report=self.report,
            op_in_span=self.op_in_span,
        )  # fmt: skip


def runs_of(mask: NDArray[np.bool_]) -> tuple[tuple[int, int], ...]:
    """Half-open ranges where ``mask`` is True."""
    idx = np.flatnonzero(mask)
    return tuple((int(idx[a]), int(idx[b - 1]) + 1) for a, b in runs(idx))


def loop_type_of_tag(tag: str | None) -> str | None:
    """The loop type the ISA letters of a tag name, or None when they say none.

    Examples
    --------
    >>> loop_type_of_tag("2411FIC20102"), loop_type_of_tag("LYCDU.RHT.7050-342_LIC10112")
    ('flow', 'level')
    >>> loop_type_of_tag("2411PDIC10321"), loop_type_of_tag("XV-100")
    ('pressure', None)
    """
    if not tag:
        return None
    for letters in reversed(_ISA.findall(tag.upper())):
        if "C" in letters[1:] or letters[-1] in "IRT":
            kind = _LETTER_TYPES.get(letters[0])
            if kind is not None:
                return kind
    return None


# ---------------------------------------------------------------------------------------
# finding the columns


def find_role(
    names: Sequence[str], given: Column | None, role: str, option: str, table: RawTable
) -> int | None:
    """Position (among ``names``) of the column or tag of ``role``; None if absent."""
    if given is not None:
        if isinstance(given, int) or (isinstance(given, str) and given.strip().isdigit()):
            if isinstance(given, str) and given in names:
                return list(names).index(given)
            pos = int(given)
            if not 0 <= pos < len(names):
                raise DataError(
                    f"{table.source}: {option} {pos}: the file has {len(names)} columns "
                    f"(positions 0..{len(names) - 1})",
                    params=(option,),
                )
            return pos
        hits = matching_columns(names, str(given))
        if len(hits) > 1:
            shown = ", ".join(repr(names[i]) for i in hits[:6])
            raise DataError(
                f"{table.source}: {option} '{given}' matches {len(hits)} columns ({shown}); "
                "give the full name",
                params=(option,),
            )
        if not hits:
            have = ", ".join(repr(n) for n in list(names)[:12])
            raise DataError(
                f"{table.source}: no column '{given}' for {option} (columns are {have})",
                params=(option,),
            )
        return hits[0]
    for cand in _CANDIDATES[role]:
        hits = matching_columns(names, cand)
        if len(hits) == 1:
            return hits[0]
    return None


def required_role(pos: int | None, table: RawTable, role: str, names: Sequence[str]) -> int:
    if pos is not None:
        return pos
    what = {"op": "controller output (OP)", "pv": "process variable (PV)"}[role]
    have = ", ".join(repr(n) for n in list(names)[:12])
    raise DataError(
        f"{table.source}: no {what} column found (columns are {have}); name it with {role}_col",
        params=(f"{role}_col",),
    )


# ---------------------------------------------------------------------------------------
# the mode column


def mode_flags(
    table: RawTable, col: int, rows: NDArray[np.bool_] | None, auto_modes: Sequence[str]
) -> NDArray[np.float64]:
    """1.0 where the mode is automatic, 0.0 where not, NaN where the cell is empty."""
    numeric = table.numeric_columns()
    if numeric is not None:
        cells = numeric[col] if rows is None else numeric[col][rows]
        texts = np.array([f"{float(c):g}" for c in cells], dtype=object)
    else:
        s = table.frame[col]
        if rows is not None:
            s = s[rows]
        raw = s.to_numpy(dtype=object)
        texts = np.empty(raw.size, dtype=object)
        for i, c in enumerate(raw):
            if c is None or (isinstance(c, float) and np.isnan(c)):
                texts[i] = ""
            elif isinstance(c, int | float | np.number) and not isinstance(c, bool):
                texts[i] = f"{float(c):g}"
            else:
                texts[i] = str(c).strip()
    wanted = {m.strip().lower() for m in auto_modes}
    out = np.zeros(texts.size)
    for i, t in enumerate(texts):
        t = str(t).lower()
        out[i] = np.nan if t in ("", "nan") else (1.0 if t in wanted else 0.0)
    return out
