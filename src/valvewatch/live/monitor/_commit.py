"""One valve's commit, prepared by its :class:`ValveMonitor` and run in a store transaction.

:meth:`ValveMonitor.prepare_commit` takes what waits to be written (the verdicts, the
journal notes, the detector's resumable state after them) into a :class:`CommitJob`,
which holds no reference to the monitor: the job can run on the store writer's thread
(:class:`~valvewatch.live.store._writer.StoreWriter`) while the monitor goes on with new
samples. :meth:`CommitJob.run` judges the verdicts from the alarm *stored* (an
operator may have acknowledged or shelved it from the command line) and writes
windows, journal rows and the valve's state in one :meth:`Store.transaction`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from ...ne107 import NE107
from .._status import WindowEvidence
from ..alarms import AlarmState, AlarmStatus, ScoredWindow, Transition
from ..config import ValveConfig
from ..store import DIAGNOSED, Store, WindowRecord, status_inputs_to_dict
from ._diagnosis import WindowDiagnosis
from ._judging import PendingWindow, judge

__all__ = ["CommitJob", "CommitResult", "LateDiagnosis"]


class LateDiagnosis(NamedTuple):
    """A faulty window diagnosed after it was stored (queued: see ``_diagnose_step``).

    ``seq`` is its number, ``raised`` whether it raised the alarm, ``time`` the valve's
    last sample time when the diagnosis was made (the journal row's time).
    """

    seq: int
    raised: bool
    diagnosis: WindowDiagnosis
    time: float

    def row(self, state: AlarmState, priority: str) -> Transition:
        """The journal row: ``diagnosed`` for the raising window (the alarm takes its
        diagnosis), ``window_diagnosed`` for another one."""
        d = self.diagnosis
        what = "the window that raised the alarm" if self.raised else "a faulty window"
        return Transition(
            self.time,
            state,
            state,
            f"window {self.seq} ({what}) diagnosed: {d.condition or d.text}",
            DIAGNOSED if self.raised else "window_diagnosed",
            priority=priority,
            diagnosis=d.text,
            ranked=d.ranked,
            condition=d.condition,
            action=d.action,
            window_seq=self.seq,
            fault=d.fault,
        )


@dataclass(frozen=True)
class CommitResult:
    """What a commit wrote, and the valve's alarm and status after it (``transitions``:
    the state changes, and a late diagnosis of the raising window, event ``diagnosed``)."""

    valve: str
    records: list[WindowRecord]
    transitions: list[Transition]
    alarm: AlarmStatus
    seq: int
    status: NE107
    reasons: tuple[str, ...]
    evidence: WindowEvidence | None


@dataclass(frozen=True)
class CommitJob:
    """A valve's pending verdicts and notes with the state to store after them.

    ``detector`` is the monitor's resumable state; its samples may be arrays, which
    :meth:`run` makes lists (on the writer's thread, not the monitor's loop).
    """

    cfg: ValveConfig
    pending: tuple[PendingWindow, ...]
    notes: tuple[tuple[float, str, str], ...]
    last_time: float | None
    detector: dict[str, Any] | None
    status: NE107
    reasons: tuple[str, ...]
    evidence: WindowEvidence | None
    signal_problem: str | None
    now: float
    recent: tuple[ScoredWindow, ...] = ()
    late: tuple[LateDiagnosis, ...] = ()

    @property
    def valve(self) -> str:
        return self.cfg.name

    def run(self, store: Store) -> CommitResult:
        """Judge the verdicts from the stored alarm and write everything in one transaction."""
        with store.transaction(self.valve) as tx:
            seq = tx.state.window_seq + len(self.pending)
            # the stored alarm: an operator may have changed it
            j = judge(
                self.cfg,
                self.pending,
                alarm=tx.state.alarm,
                seq=tx.state.window_seq,
                status=self.status,
                reasons=self.reasons,
                evidence=self.evidence,
                signal_problem=self.signal_problem,
                recent=self.recent,
            )
            tx.add_windows(j.records)
            tx.add_traces(
                [
                    replace(pw.trace, seq=r.seq)
                    for pw, r in zip(self.pending, j.records, strict=True)
                    if pw.trace is not None
                ]
            )
            tx.add_transitions(j.transitions)
            late = [x.row(j.alarm.state, self.cfg.alarm.priority) for x in self.late]
            tx.add_transitions(late)
            for t, event, cause in self.notes:
                tx.note(t, event, cause)
            tx.state = replace(
                tx.state,
                last_sample_time=self.last_time,
                detector=_lists(self.detector),
                alarm=j.alarm,
                alarm_config=self.cfg.alarm,
                status=j.status,
                reasons=j.reasons,
                status_inputs=status_inputs_to_dict(
                    self.cfg.envelope, j.evidence, self.signal_problem
                ),
                updated_at=float(self.now),
            )
        # the raise's late diagnosis is an update of the alarm: passed on with the changes
        shown = j.transitions + [t for t in late if t.event == DIAGNOSED]
        return CommitResult(
            self.valve, j.records, shown, j.alarm, seq, j.status, j.reasons, j.evidence
        )


def _lists(x: Any) -> Any:
    """``x`` with every array in it (at any depth of dicts) made a list: JSON-able."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, dict):
        return {k: _lists(v) for k, v in x.items()}
    return x
