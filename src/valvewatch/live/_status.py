"""NAMUR NE 107 status of a monitored valve (the :class:`~valvewatch.ne107.NE107` type).

The status says, in the language the control system already shows, whether the
detector's verdict can be trusted and what it says:

=========================  ====  ==================================================
NE 107                     code  when
=========================  ====  ==================================================
Failure                    1     the signals are bad, stale or missing, or every
                                 sample is refused (stamped ahead of the monitor's
                                 clock): nothing can be judged
Function check             2     the alarm is shelved or out of service, or there is
                                 no movement to judge (the input changed by no more
                                 than the friction band over the whole window), or
                                 samples were refused while the window's came, or
                                 the routine-data verdict of the last window is "not
                                 enough excitation" or "signal problem" (it could
                                 not be judged, which is not a failure)
Out of specification       3     the input left the range the model was trained on,
                                 or the valve sat at a travel stop longer than in the
                                 training data, or the last window's routine-data
                                 verdict is "outside the trained envelope": the model
                                 is extrapolating
Maintenance required       4     a confirmed fault alarm (the alarm condition is
                                 active after the on-delay)
Good ("OK")                0     none of the above
=========================  ====  ==================================================

Precedence, when several hold, is NE 107's own order of severity: Failure, then
Function check, then Out of specification, then Maintenance required, then Good. The
reasons for every condition that holds are returned, not only the winning one, so an
operator sees "maintenance required (alarm active); input outside the trained range".

Everything here is a pure function of its arguments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from .._validation import Options, check, check_param
from .._words import plural
from ..ne107 import NE107
from .alarms import AlarmState

__all__ = [
    "PRECEDENCE",
    "SIGNAL_PROBLEMS",
    "StatusResult",
    "TrainingEnvelope",
    "WindowEvidence",
    "device_status",
    "evidence_of",
    "training_envelope",
    "window_evidence",
]

#: Kinds of signal problem that make the status Failure: ``clock_ahead`` is a source
#: whose every sample is refused, stamped too far ahead of the monitor's clock.
SIGNAL_PROBLEMS: tuple[str, ...] = ("bad", "stale", "missing", "clock_ahead")

_PROBLEM_REASONS = {
    "clock_ahead": "signals refused: their source time is ahead of the monitor's clock",
}


#: The NE 107 status a routine-data verdict that could not judge its window gives.
_NOT_JUDGED = {"outside the trained envelope": NE107.OFF_SPEC}


#: Highest first: the order in which :func:`device_status` picks the status.
PRECEDENCE: tuple[NE107, ...] = (
    NE107.FAILURE,
    NE107.CHECK_FUNCTION,
    NE107.OFF_SPEC,
    NE107.MAINTENANCE_REQUIRED,
    NE107.NORMAL,
)


@dataclass(frozen=True)
class TrainingEnvelope:
    """What the model has seen in training, to tell when it is extrapolating.

    Parameters
    ----------
    input_low, input_high : float
        Range of the normalised input in the training data (0..1 spans the input range).
    max_stop_s : float
        Longest time the stem stayed at a travel stop (0 or 1) in training, s.
    friction : float
        Friction band, fraction of stroke: an input that moves less than this over a
        whole window gives no movement to judge (default 0.05, the paper's valve).
    stop_tolerance : float
        Distance from 0 or 1 (fraction of stroke) counted as at a stop (default 0.005).
    input_tolerance : float
        Slack beyond the trained input range before it counts as left (default 0.01).
    """

    input_low: float = 0.0
    input_high: float = 1.0
    max_stop_s: float = math.inf
    friction: float = 0.05
    stop_tolerance: float = 0.005
    input_tolerance: float = 0.01

    def __post_init__(self) -> None:
        o = "TrainingEnvelope"
        for name in ("input_low", "input_high"):
            v = getattr(self, name)
            check_param(o, name, _finite(v), "a finite number", v)
        check_param(
            o,
            "input_high",
            self.input_high > self.input_low,
            f"greater than input_low ({self.input_low})",
            self.input_high,
        )
        v = self.max_stop_s
        check_param(
            o,
            "max_stop_s",
            isinstance(v, int | float) and not math.isnan(v) and v >= 0,
            "a number of seconds >= 0",
            v,
        )
        for name in ("friction", "stop_tolerance", "input_tolerance"):
            v = getattr(self, name)
            check_param(o, name, _finite(v) and 0 <= v < 1, "a fraction in [0, 1)", v)


def _finite(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _longest_stop_run(y: NDArray[np.float64], tol: float) -> int:
    at = (y <= tol) | (y >= 1.0 - tol)
    if not at.any():
        return 0
    # lengths of the runs of True
    edges = np.diff(np.r_[0, at.astype(np.int8), 0])
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return int((ends - starts).max())


def _as_pair(u: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim != 1 or ua.shape != ya.shape or ua.size == 0:
        raise ParameterError(
            f"The 'u' and 'y' arguments must be 1-D of one non-zero length. Got {ua.shape} and "
            f"{ya.shape}.",
            parameter="u", expected="1-D of y's non-zero length", given=ua, shown=str(ua.shape),
        )  # fmt: skip
    return ua, ya


def training_envelope(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    *,
    friction: float = 0.05,
    stop_tolerance: float = 0.005,
) -> TrainingEnvelope:
    """The envelope of a training record: its input range and longest stay at a stop.

    Parameters
    ----------
    u : array_like of shape (n,)
        Normalised input of the training data.
    y : array_like of shape (n,)
        Stem position of the training data, fraction of stroke.
    dt : float
        Sample time, s.
    friction, stop_tolerance : float
        As in :class:`TrainingEnvelope`.

    Examples
    --------
    >>> import numpy as np
    >>> env = training_envelope([0.1, 0.5, 0.9, 1.0, 1.0], [0.1, 0.5, 0.9, 1.0, 1.0], 0.1)
    >>> (env.input_low, env.input_high, round(env.max_stop_s, 6))
    (0.1, 1.0, 0.2)
    """
    ua, ya = _as_pair(u, y)
    check_param("training_envelope", "dt", _finite(dt) and dt > 0, "a positive number", dt)
    return TrainingEnvelope(
        input_low=float(np.nanmin(ua)),
        input_high=float(np.nanmax(ua)),
        max_stop_s=_longest_stop_run(ya, stop_tolerance) * float(dt),
        friction=friction,
        stop_tolerance=stop_tolerance,
    )


@dataclass(frozen=True)
class WindowEvidence:
    """What one window's signals say about whether the verdict can be judged.

    Attributes
    ----------
    input_min, input_max : float
        Range of the normalised input over the window.
    outside_range : int
        Samples whose input is outside the trained range (with its tolerance).
    stop_s : float
        Longest stay at a travel stop within the window, s.
    refused_ahead : int
        Samples refused while the window's samples arrived, stamped too far ahead of
        the monitor's clock (see :class:`~valvewatch.live.ValveMonitor`).
    cannot_tell : bool
        The window, with the hole a refused sample left in it, scored over the limit:
        the verdict cannot tell a fault from the hole, so it is not counted as faulty.
    not_judged : str or None
        The routine-data verdict of a window that could not be judged (``not enough
        excitation``, ``outside the trained envelope``, ``signal problem``); None: judged,
        or no routine-data judgement.
    """

    input_min: float
    input_max: float
    outside_range: int
    stop_s: float
    refused_ahead: int = 0
    cannot_tell: bool = False
    not_judged: str | None = None

    @property
    def input_change(self) -> float:
        """How far the input moved over the window (max - min), normalised units."""
        return self.input_max - self.input_min


def window_evidence(
    u: ArrayLike, y: ArrayLike, dt: float, envelope: TrainingEnvelope
) -> WindowEvidence:
    """Measure one window's input range, excursions and stays at a stop.

    Parameters
    ----------
    u : array_like of shape (n,)
        Normalised input over the window.
    y : array_like of shape (n,)
        Measured stem position over the window, fraction of stroke.
    dt : float
        Sample time, s.
    envelope : TrainingEnvelope
        What the model was trained on.
    """
    ua, ya = _as_pair(u, y)
    check_param("window_evidence", "dt", _finite(dt) and dt > 0, "a positive number", dt)
    return evidence_of(ua, ya, float(dt), envelope)


def evidence_of(
    ua: NDArray[np.float64], ya: NDArray[np.float64], dt: float, envelope: TrainingEnvelope
) -> WindowEvidence:
    """:func:`window_evidence` of 1-D float64 arrays of one length and a positive ``dt``,
    unchecked (the live monitor's windows, made by it)."""
    lo = envelope.input_low - envelope.input_tolerance
    hi = envelope.input_high + envelope.input_tolerance
    return WindowEvidence(
        input_min=float(ua.min()),
        input_max=float(ua.max()),
        outside_range=int(np.count_nonzero((ua < lo) | (ua > hi))),
        stop_s=_longest_stop_run(ya, envelope.stop_tolerance) * dt,
    )


@dataclass(frozen=True)
class StatusResult:
    """The NE 107 status and every reason that holds (the winning one first)."""

    status: NE107
    reasons: tuple[str, ...]

    def to_dict(self) -> dict[str, object]:
        return {
            "status": self.status.key,
            "code": int(self.status),
            "label": self.status.label,
            "reasons": list(self.reasons),
        }


def device_status(
    *,
    alarm_state: AlarmState,
    alarm_active: bool,
    evidence: WindowEvidence | None,
    envelope: TrainingEnvelope,
    signal_problem: str | None = None,
) -> StatusResult:
    """The NE 107 status of a valve (see the module's table and precedence).

    Parameters
    ----------
    alarm_state : AlarmState
        The valve's alarm state.
    alarm_active : bool
        The alarm's debounced condition (a confirmed fault).
    evidence : WindowEvidence or None
        The last window's evidence; None when no window has been judged yet.
    envelope : TrainingEnvelope
        What the model was trained on.
    signal_problem : {'bad', 'stale', 'missing', 'clock_ahead'} or None
        What is wrong with the signals, if anything.

    Returns
    -------
    StatusResult

    Examples
    --------
    >>> from valvewatch.live import AlarmState
    >>> ev = WindowEvidence(0.2, 0.8, 0, 0.0)
    >>> r = device_status(alarm_state=AlarmState.UNACKNOWLEDGED, alarm_active=True,
    ...                   evidence=ev, envelope=TrainingEnvelope())
    >>> r.status.label, int(r.status)
    ('Maintenance required', 4)
    """
    check("device_status", "signal_problem", signal_problem, Options((*SIGNAL_PROBLEMS, None)))
    found: dict[NE107, list[str]] = {s: [] for s in PRECEDENCE}
    if signal_problem is not None:
        found[NE107.FAILURE].append(
            _PROBLEM_REASONS.get(signal_problem, f"signals {signal_problem}")
        )
    if alarm_state is AlarmState.SHELVED:
        found[NE107.CHECK_FUNCTION].append("alarm shelved")
    elif alarm_state is AlarmState.SUPPRESSED:
        found[NE107.CHECK_FUNCTION].append("alarm out of service")
    if evidence is None:
        if signal_problem is None:
            found[NE107.CHECK_FUNCTION].append("no window judged yet")
    else:
        if evidence.input_change <= envelope.friction:
            found[NE107.CHECK_FUNCTION].append(
                f"no movement to judge: input changed by {100 * evidence.input_change:.2g} % "
                f"over the window, friction band {100 * envelope.friction:.2g} %"
            )
        if evidence.refused_ahead:
            found[NE107.CHECK_FUNCTION].append(
                f"{plural(evidence.refused_ahead, 'sample')} refused: source time ahead of the "
                "monitor's clock"
            )
        if evidence.cannot_tell:
            found[NE107.CHECK_FUNCTION].append(
                "cannot tell: the window scored over the limit with the hole of a refused "
                "sample in it (not counted as faulty)"
            )
        if evidence.not_judged is not None:
            found[_NOT_JUDGED.get(evidence.not_judged, NE107.CHECK_FUNCTION)].append(
                f"cannot tell: {evidence.not_judged} in the last window (not judged)"
            )
        if evidence.outside_range:
            found[NE107.OFF_SPEC].append(
                f"input outside the trained range {envelope.input_low:.3g}..."
                f"{envelope.input_high:.3g} ({evidence.outside_range} samples)"
            )
        if evidence.stop_s > envelope.max_stop_s:
            found[NE107.OFF_SPEC].append(
                f"at a travel stop for {evidence.stop_s:.3g} s, longer than in training "
                f"({envelope.max_stop_s:.3g} s)"
            )
    if alarm_active and alarm_state not in (AlarmState.SHELVED, AlarmState.SUPPRESSED):
        found[NE107.MAINTENANCE_REQUIRED].append(f"fault alarm {alarm_state.value}")
    reasons = [r for s in PRECEDENCE for r in found[s]]
    status = next((s for s in PRECEDENCE if found[s]), NE107.NORMAL)
    return StatusResult(status, tuple(reasons))
