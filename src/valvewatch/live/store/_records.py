"""The values the store keeps: window verdicts, a valve's state, journal rows.

Also the checks and conversions the store and its callers share: valve names, ISO 8601
times, and the JSON form of the NE 107 status inputs.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import re
from dataclasses import asdict, dataclass, field
from typing import Any

from ..._advice import advice, signals_lost_words
from ..._errors import ParameterError
from ...ne107 import NE107
from ...pipeline import verdicts
from .._status import TrainingEnvelope, WindowEvidence, device_status
from ..alarms import AlarmConfig, AlarmStatus, initial_status

__all__ = [
    "JournalEntry",
    "ValveState",
    "WindowRecord",
    "alarm_dict",
    "check_valve_name",
    "status_from_inputs",
    "status_inputs_to_dict",
    "to_datetime",
]

_VALVE_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


def check_valve_name(name: object) -> str:
    """Return ``name`` if it can name a valve (letters, digits, ``_ . -``; 1..64), else raise."""
    if not isinstance(name, str) or not _VALVE_RE.match(name):
        raise ParameterError(
            "A valve name must be 1..64 letters, digits, '_', '.' or '-' starting with a "
            f"letter or digit. Got {name!r} instead."
        )
    return name


def to_datetime(t: float | None) -> str | None:
    """Unix time in s as an ISO 8601 UTC text (``2026-12-15T10:00:00.000000+00:00``)."""
    if t is None:
        return None
    return _dt.datetime.fromtimestamp(t, tz=_dt.UTC).isoformat(timespec="microseconds")


@dataclass(frozen=True)
class WindowRecord:
    """One window verdict as stored.

    Attributes
    ----------
    seq : int
        The valve's window number, 1, 2, ... (consecutive over the valve's life).
    start_time, end_time : float
        Wall-clock time of the window's first sample and of the sample after its last
        (source time stamps), Unix s.
    energy_input, energy_output, energy_residual : float
        The window energies (sums of squares of the normalised signals).
    score, threshold : float
        The decision rule's score and threshold; faulty when score > threshold.
    residual_rms_pct : float
        Rms residual over the window, % of stroke.
    faulty : bool
        The verdict.
    status : NE107
        The valve's NE 107 status after this window.
    diagnosis_fault, diagnosis_size, diagnosis_unit : str, float, str or None
        The top hypothesis of a faulty window's diagnosis (``'unknown'`` when none
        explains it; None: no diagnosis).
    diagnosis : str or None
        A faulty window's diagnosis in words, or why it has none.
    verdict : str or None
        The window's verdict word (one of :data:`valvewatch.pipeline.VERDICTS`); None:
        ``faulty`` or ``normal`` from :attr:`faulty` (:attr:`verdict_word`).
    """

    seq: int
    start_time: float
    end_time: float
    energy_input: float
    energy_output: float
    energy_residual: float
    score: float
    threshold: float
    residual_rms_pct: float
    faulty: bool
    status: NE107
    diagnosis_fault: str | None = None
    diagnosis_size: float | None = None
    diagnosis_unit: str | None = None
    diagnosis: str | None = None
    verdict: str | None = None

    @property
    def verdict_word(self) -> str:
        """:attr:`verdict`, or ``faulty`` / ``normal`` from :attr:`faulty` without one."""
        if self.verdict is not None:
            return self.verdict
        return verdicts([self.faulty])[0]


@dataclass(frozen=True)
class ValveState:
    """What the store keeps about one valve between runs.

    Attributes
    ----------
    valve : str
    window_seq : int
        Number of the last committed window (0: none yet).
    last_sample_time : float or None
        Source time of the last sample fed to the detector, Unix s.
    detector : dict or None
        :meth:`StreamingDetector.state` after that sample.
    alarm : AlarmStatus
    alarm_config : AlarmConfig
    status : NE107
    reasons : tuple of str
        Why the status is what it is.
    status_inputs : dict or None
        The inputs of :func:`device_status` other than the alarm (``envelope``,
        ``evidence``, ``signal_problem``), so that an operator action can update the
        status without the monitor.
    updated_at : float
        When this row was last written, Unix s.
    """

    valve: str
    window_seq: int = 0
    last_sample_time: float | None = None
    detector: dict[str, Any] | None = None
    alarm: AlarmStatus = field(default_factory=initial_status)
    alarm_config: AlarmConfig = field(default_factory=AlarmConfig)
    status: NE107 = NE107.CHECK_FUNCTION
    reasons: tuple[str, ...] = ("no window judged yet",)
    status_inputs: dict[str, Any] | None = None
    updated_at: float = 0.0


@dataclass(frozen=True)
class JournalEntry:
    """One row of the alarm journal."""

    id: int
    valve: str
    time: float
    event: str
    from_state: str
    to_state: str
    cause: str
    by: str
    priority: str | None = None
    diagnosis: str | None = None
    ranked: str | None = None
    condition: str | None = None
    action: str | None = None
    onset: float | None = None
    window_seq: int | None = None
    fault: str | None = None

    def to_dict(self) -> dict[str, object]:
        """The row as JSON: ``ranked`` parsed (the list of hypotheses, or None)."""
        d = asdict(self)
        d["time"] = to_datetime(self.time)
        d["onset"] = to_datetime(self.onset)
        d["ranked"] = self.parse_ranked(self.ranked)
        return d

    @staticmethod
    def parse_ranked(text: str | None) -> Any:
        """The ranked hypotheses stored as JSON text (None when empty or unreadable)."""
        if not text:
            return None
        try:
            return json.loads(text)
        except ValueError:
            return None


def status_inputs_to_dict(
    envelope: TrainingEnvelope, evidence: WindowEvidence | None, signal_problem: str | None
) -> dict[str, Any]:
    """The JSON form of the status inputs kept in :attr:`ValveState.status_inputs`."""
    env = asdict(envelope)
    if math.isinf(env["max_stop_s"]):
        env["max_stop_s"] = None
    return {
        "envelope": env,
        "evidence": None if evidence is None else asdict(evidence),
        "signal_problem": signal_problem,
    }


def status_from_inputs(st: ValveState, alarm: AlarmStatus) -> tuple[NE107, tuple[str, ...]]:
    """The NE 107 status of ``st`` with ``alarm``, from its stored status inputs."""
    si = st.status_inputs
    if si is None:
        env, ev, problem = TrainingEnvelope(), None, None
    else:
        e = dict(si["envelope"])
        if e.get("max_stop_s") is None:
            e["max_stop_s"] = math.inf
        env = TrainingEnvelope(**e)
        ev = None if si["evidence"] is None else WindowEvidence(**si["evidence"])
        problem = si["signal_problem"]
    r = device_status(
        alarm_state=alarm.state,
        alarm_active=alarm.active,
        evidence=ev,
        envelope=env,
        signal_problem=problem,
    )
    return r.status, r.reasons


def alarm_dict(
    st: ValveState,
    last: tuple[float, str] | None,
    diag: dict[str, Any] | None,
) -> dict[str, Any]:
    """A valve's alarm as :meth:`Store.alarms` gives it, from its state, its last state
    change (time, cause) and its last raise with its diagnosis (``last_raise``).

    ``cause`` is the valve's condition in words (``'friction rose from 5.0 % to about
    10 % of stroke'``, ``'diagnosis coming'``, and ``'signals lost since 14:02 UTC'``
    first while the signals are lost), falling back to the last state change's cause;
    ``detail`` is the detector's sentence (the state change's cause).
    """
    a = st.alarm
    d = diag or {}
    problem = None if st.status_inputs is None else st.status_inputs.get("signal_problem")
    causes = [str(d["condition"])] if d.get("condition") else []
    actions = [str(d["action"])] if d.get("action") else []
    if problem in ("stale", "missing"):
        since = to_datetime(st.last_sample_time)
        causes.insert(0, signals_lost_words(None if since is None else since[11:16] + " UTC"))
        actions.insert(0, advice("signals_lost"))
    detail = None if last is None else last[1]
    return {
        "valve": st.valve,
        "state": a.state.value,
        "raised_at": to_datetime(a.raised_at),
        "active": a.active,
        "acknowledged": a.acknowledged,
        "shelved_until": to_datetime(a.shelved_until),
        "chattering": a.chattering(st.alarm_config),
        "activations": len(a.activations),
        "status": st.status.key,
        "status_code": int(st.status),
        "reasons": list(st.reasons),
        "last_change": None if last is None else to_datetime(last[0]),
        "cause": "; ".join(causes) if causes else detail,
        "detail": detail,
        "action": "; ".join(actions) or None,
        "onset": to_datetime(d.get("onset")),
        "priority": st.alarm_config.priority,
        "diagnosis": d.get("diagnosis"),
        "ranked": JournalEntry.parse_ranked(d.get("ranked")),
    }
