"""One monitored valve, without I/O: samples in, window verdicts, alarm and NE 107 out.

``_monitor`` is the :class:`ValveMonitor`; ``_signal_track`` one signal's samples and its
frozen-value watch; ``_judging`` the alarm stepped and the status for pending verdicts;
``_commit`` one valve's commit, run in a store transaction; ``_diagnosis`` and
``_diagnose_step`` the diagnosis of a faulty window, off the event loop; ``_batch``
many valves' detector steps with their predictors' free runs made in one call;
``_routine`` the model's routine-data judgement of each window (``detect``'s verdicts).
"""

from ._batch import process_many
from ._commit import CommitJob, CommitResult
from ._diagnose_step import DiagnosisQueue
from ._diagnosis import WindowDiagnosis
from ._judging import raises
from ._monitor import PendingWindow, ValveMonitor

__all__ = [
    "CommitJob",
    "CommitResult",
    "DiagnosisQueue",
    "PendingWindow",
    "ValveMonitor",
    "WindowDiagnosis",
    "process_many",
    "raises",
]
