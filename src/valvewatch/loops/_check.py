"""``check_loop``: everything loop-check says about one record (and ``check_loops`` for several)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from ..data import LoopRecord
from ._bicoherence import bicoherence_test
from ._curve_fit import he_curve_fit
from ._hammerstein import HammersteinFit, fit_hammerstein, hammerstein_test
from ._health import ValveHealth, valve_health
from ._horch import horch_test
from ._oscillation import Oscillation, loop_error, oscillation, shared_oscillations
from ._prepare import LoopSignals, loop_signals
from ._result import CANNOT_TELL, STICTION, MethodResult
from ._verdict import Thresholds, Verdict, combine, gate

__all__ = ["LoopCheck", "check_loop", "check_loops"]


@dataclass(frozen=True, eq=False)
class LoopCheck:
    """What loop-check found in one loop record.

    Attributes
    ----------
    record : LoopRecord
        The record.
    signals : LoopSignals or None
        The stretch judged (the longest in automatic), None when there was none long
        enough.
    oscillation : Oscillation
        Thornhill's test of the judged stretch's error (or of the whole record).
    oscillation_source : str
        ``"shared"`` (another loop checked with it has the same oscillation), ``"own"``
        (other loops were checked and none has it), or ``"unknown"``.
    shared_with : tuple of str
        The loops (tags, or files) sharing the oscillation.
    verdict : Verdict
        The combined stiction verdict, its probability and why.
    size_pct, slip_jump_pct : float or None
        The stiction's S and J (% of span) when the verdict is stiction.
    interval_pct : (float, float) or None
        The interval of S.
    methods : tuple of MethodResult
        Every method's own verdict.
    fit : HammersteinFit or None
        The sticking-valve model fitted to the stretch.
    health : ValveHealth
        Travel, reversals, time at the limits and in manual.
    """

    record: LoopRecord
    signals: LoopSignals | None
    oscillation: Oscillation
    verdict: Verdict
    size_pct: float | None
    slip_jump_pct: float | None
    interval_pct: tuple[float, float] | None
    methods: tuple[MethodResult, ...]
    fit: HammersteinFit | None
    health: ValveHealth
    oscillation_source: str = "unknown"
    shared_with: tuple[str, ...] = field(default_factory=tuple)

    @property
    def name(self) -> str:
        return self.record.tag or self.record.source or "loop"

    @property
    def judged_signal(self) -> NDArray[np.float64]:
        """The signal the oscillation was judged on (the error of the judged stretch, or
        of the whole record when none was judged): what shared oscillations compare."""
        if self.signals is not None:
            return self.signals.error
        return loop_error(self.record.pv, self.record.sp)[0]

    def to_dict(self) -> dict[str, object]:
        """The object ``loop-check --json`` prints (see DESIGN.md)."""
        osc = self.oscillation
        rec = self.record
        seg = None if self.signals is None else [self.signals.start, self.signals.stop]
        return {
            "oscillation": {
                "present": osc.present, "period_s": osc.period_s,
                "regularity": osc.regularity, "source": self.oscillation_source,
                "shared_with": list(self.shared_with), "signal": osc.signal,
            },
            "stiction": {
                "verdict": self.verdict.verdict,
                "probability": self.verdict.probability,
                "size_pct": self.size_pct, "slip_jump_pct": self.slip_jump_pct,
                "interval_pct": None if self.interval_pct is None else list(self.interval_pct),
                "reason": self.verdict.reason,
                "methods": [m.to_dict() for m in self.methods],
            },
            "valve": self.health.to_dict(),
            "samples": rec.n_samples, "dt_s": rec.dt, "source": rec.source, "tag": rec.tag,
            "loop_type": rec.loop_type, "loop_type_source": rec.loop_type_source,
            "op_in_span": rec.op_in_span, "judged_samples": seg,
        }  # fmt: skip


def _methods(s: LoopSignals) -> tuple[tuple[MethodResult, ...], HammersteinFit | None]:
    fit = fit_hammerstein(s)
    found = (horch_test(s), he_curve_fit(s), bicoherence_test(s), hammerstein_test(s, fit))
    return found, fit


def check_loop(
    record: LoopRecord,
    *,
    integrating: bool | None = None,
    thresholds: Thresholds | None = None,
) -> LoopCheck:
    """Oscillation, stiction (with its size) and valve health of one loop record.

    Parameters
    ----------
    record : LoopRecord
        The loop (:func:`~valvewatch.data.read_loop`).
    integrating : bool, optional
        Whether the process integrates (a level); by default from the record's loop type.
    thresholds : Thresholds, optional
        The combined verdict's thresholds (default :class:`Thresholds`).
    """
    t = Thresholds() if thresholds is None else thresholds
    s = loop_signals(record, integrating)
    health = valve_health(record)
    seg = record.longest_segment()
    n_auto = 0 if seg is None else seg[1] - seg[0]
    why = gate(s, n_auto)
    if s is None or why is not None:
        osc = s.oscillation if s is not None else _whole_record_oscillation(record)
        v = Verdict(CANNOT_TELL, 0.5, 0.0, why or "")
        return LoopCheck(record, s, osc, v, None, None, None, (), None, health)
    methods, fit = _methods(s)
    v = combine(s, {m.name: m for m in methods}, fit, t)
    stiction = v.verdict == STICTION and fit is not None
    return LoopCheck(
        record, s, s.oscillation, v,
        fit.size_pct if stiction and fit else None,
        fit.slip_jump_pct if stiction and fit else None,
        fit.interval_pct if stiction and fit else None,
        methods, fit, health,
    )  # fmt: skip


def _whole_record_oscillation(record: LoopRecord) -> Oscillation:
    x, which = loop_error(record.pv, record.sp)
    return oscillation(x, record.dt, which)


def check_loops(
    records: Sequence[LoopRecord],
    *,
    integrating: bool | None = None,
    thresholds: Thresholds | None = None,
) -> list[LoopCheck]:
    """:func:`check_loop` for each record, and which of them share an oscillation."""
    checks = [check_loop(r, integrating=integrating, thresholds=thresholds) for r in records]
    if len(checks) < 2:
        return checks
    shared = shared_oscillations([(c.judged_signal, c.record.dt, c.oscillation) for c in checks])
    out = []
    for c, others in zip(checks, shared, strict=True):
        if not c.oscillation.present:
            out.append(c)
            continue
        names = tuple(checks[j].name for j, _ in others)
        out.append(replace(c, oscillation_source="shared" if names else "own", shared_with=names))
    return out
