"""Judging a valve's pending window verdicts: the alarm stepped, the NE 107 status (pure).

:func:`judge` is what :class:`~valvewatch.live.ValveMonitor` does with the verdicts
waiting to be committed, both when it commits them (from the alarm stored, which an
operator may have changed) and when it shows them before the commit
(:meth:`~valvewatch.live.ValveMonitor.preview`, from its own copy of the alarm).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ...detection import FAULTY, NORMAL, WindowVerdict, residual_rms_pct
from ...ne107 import NE107
from .._status import WindowEvidence, device_status, evidence_of
from ..alarms import (
    AlarmState,
    AlarmStatus,
    ScoredWindow,
    Transition,
    Window,
    estimate_onset,
    step,
)
from ..config import ValveConfig
from ..store import TraceRecord, WindowRecord
from ._diagnosis import COMING, DiagnosisJob, WindowDiagnosis, not_diagnosed

__all__ = ["Judgement", "PendingWindow", "judge", "pending_window", "raises"]

#: The verdicts of a window that was judged (the others cannot tell).
JUDGED = (NORMAL, FAULTY)


@dataclass(frozen=True)
class PendingWindow:
    """A verdict waiting to be committed, with its wall-clock times and evidence.

    ``trace`` holds its samples (stored beside the verdict), ``job`` a faulty window's
    samples to diagnose, and ``diagnosis`` the result once made (None: not yet).
    ``verdict_word`` is the routine-data verdict (None: the rule's, from ``faulty``).
    """

    verdict: WindowVerdict
    start_time: float
    end_time: float
    evidence: WindowEvidence
    trace: TraceRecord | None = None
    job: DiagnosisJob | None = None
    diagnosis: WindowDiagnosis | None = None
    verdict_word: str | None = None


def pending_window(
    cfg: ValveConfig,
    v: WindowVerdict,
    bufs: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
    a: int,
    seg_t0: float,
    *,
    verdict: str | None = None,
) -> PendingWindow:
    """The verdict ``v`` whose samples start at index ``a`` of the buffers (normalised
    input, measured and predicted position of the segment that starts at ``seg_t0``),
    with its evidence, its trace in engineering units, and, when faulty, its samples and
    the window before them (as far as the buffers reach) to diagnose. ``verdict`` is the
    routine-data verdict (None: the rule's); one that is neither normal nor faulty goes
    into the evidence (the NE 107 status's reason)."""
    bu, by, bp = bufs
    w, dt = cfg.window, cfg.dt
    start, end = seg_t0 + v.start * dt, seg_t0 + v.end * dt
    ev = evidence_of(bu[a : a + w], by[a : a + w], float(dt), cfg.envelope)
    if verdict is not None and verdict not in JUDGED:
        ev = replace(ev, not_judged=verdict)
    (lo_u, hi_u), (lo_y, hi_y) = cfg.input_range, cfg.position_range

    def eng(x: NDArray[np.float64], lo: float, hi: float) -> NDArray[np.float32]:
        return (x[a : a + w] * (hi - lo) + lo).astype(np.float32)

    trace = TraceRecord(
        seq=0,  # numbered when committed
        start_time=start,
        end_time=end,
        dt=float(dt),
        input=eng(bu, lo_u, hi_u),
        position=eng(by, lo_y, hi_y),
        predicted=eng(bp, lo_y, hi_y),
    )
    job = None
    if v.faulty:
        c = min(a, w)
        job = DiagnosisJob(bu[a - c : a + w].copy(), by[a - c : a + w].copy(), c, w, float(dt))
    return PendingWindow(v, start, end, ev, trace=trace, job=job, verdict_word=verdict)


@dataclass(frozen=True)
class Judgement:
    """The alarm, window records and transitions after the pending verdicts, and the status.

    ``evidence`` is the last window's (the one before them when nothing is pending).
    """

    alarm: AlarmStatus
    records: list[WindowRecord]
    transitions: list[Transition]
    status: NE107
    reasons: tuple[str, ...]
    evidence: WindowEvidence | None


def judge(
    cfg: ValveConfig,
    pending: Sequence[PendingWindow],
    *,
    alarm: AlarmStatus,
    seq: int,
    status: NE107,
    reasons: tuple[str, ...],
    evidence: WindowEvidence | None,
    signal_problem: str | None,
    recent: Sequence[ScoredWindow] = (),
) -> Judgement:
    """Step ``alarm`` with each pending verdict, numbering the windows after ``seq``.

    A raise carries the raising window's diagnosis: its words, the valve's condition and
    the recommended action (``'diagnosis coming'`` while it is queued), and the fault's
    onset estimated from the windows' scores (:func:`estimate_onset`).

    Parameters
    ----------
    cfg : ValveConfig
    pending : sequence of PendingWindow
    alarm : AlarmStatus
        The alarm before the verdicts.
    seq : int
        The number of the last window already recorded.
    status, reasons : NE107, tuple of str
        The status before the verdicts (kept when nothing decides another one).
    evidence : WindowEvidence or None
        The last judged window's evidence before the verdicts.
    signal_problem : {'bad', 'stale', 'missing', 'clock_ahead'} or None
        What is wrong with the signals now.
    recent : sequence of ScoredWindow
        The valve's windows before the pending ones, oldest first (for the onset).
    """
    records: list[WindowRecord] = []
    trans: list[Transition] = []
    scored = list(recent)
    for pw in pending:
        alarm, tr = step(alarm, Window(pw.end_time, pw.verdict.faulty), cfg.alarm)
        scored.append(ScoredWindow(pw.start_time, pw.end_time, pw.verdict.score, pw.verdict.faulty))
        if any(raises(t) for t in tr):
            onset = estimate_onset(scored, float(cfg.rule.threshold_))
            tr = tuple(_raise(t, pw.diagnosis, onset) if raises(t) else t for t in tr)
        trans += tr
        r = device_status(
            alarm_state=alarm.state,
            alarm_active=alarm.active,
            evidence=pw.evidence,
            envelope=cfg.envelope,
            signal_problem=None,
        )
        status, reasons = r.status, r.reasons
        seq += 1
        records.append(_window_record(cfg, seq, pw, r.status))
        evidence = pw.evidence
    if signal_problem is not None or not pending:
        # the status now: the signals' problem and the last window's evidence; without
        # either (no window judged yet, signals fine) the status is kept, unless it was
        # the Failure of a problem now gone
        r = device_status(
            alarm_state=alarm.state,
            alarm_active=alarm.active,
            evidence=evidence,
            envelope=cfg.envelope,
            signal_problem=signal_problem,
        )
        # a Failure comes of a signal problem: gone, it is not kept
        if evidence is not None or signal_problem is not None or status is NE107.FAILURE:
            status, reasons = r.status, r.reasons
    return Judgement(alarm, records, trans, status, reasons, evidence)


def raises(t: Transition) -> bool:
    """Whether ``t`` is a window's raise of the alarm."""
    return t.event == "window" and t.to_state is AlarmState.UNACKNOWLEDGED


def _raise(t: Transition, d: WindowDiagnosis | None, onset: float | None) -> Transition:
    """The raise ``t`` with the raising window's diagnosis (or 'diagnosis coming')."""
    d = COMING if d is None else d
    return replace(
        t,
        diagnosis=d.text if d.diagnosed else "",
        ranked=d.ranked,
        condition=d.condition,
        action=d.action,
        onset=onset,
        fault=d.fault,
    )


def _window_record(cfg: ValveConfig, seq: int, pw: PendingWindow, status: NE107) -> WindowRecord:
    """The stored form of a pending verdict, as window number ``seq``."""
    v = pw.verdict
    d = pw.diagnosis
    if d is None and v.faulty:
        d = COMING if pw.job is not None else not_diagnosed("not diagnosed (no samples)")
    return WindowRecord(
        seq=seq,
        start_time=pw.start_time,
        end_time=pw.end_time,
        energy_input=v.energy_input,
        energy_output=v.energy_output,
        energy_residual=v.energy_residual,
        score=v.score,
        threshold=float(cfg.rule.threshold_),
        residual_rms_pct=float(residual_rms_pct(v.energy_residual, cfg.window)),
        faulty=v.faulty,
        status=status,
        diagnosis_fault=None if d is None else d.fault,
        diagnosis_size=None if d is None else d.size,
        diagnosis_unit=None if d is None else d.unit,
        diagnosis=None if d is None else d.text,
        # a refused sample's window that scored over its limit was not judged
        verdict="signal problem" if pw.evidence.cannot_tell else pw.verdict_word,
    )
