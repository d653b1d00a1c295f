"""The values the diagnosis trials are made of: a fault case, a diagnosed row, and the
size errors of a set of rows.

They sit below the trials (:mod:`._trials`), the ramping cases (:mod:`._ramp_trials`) and
the tables by kind (:mod:`._trial_tables`), which all take them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..valve import ValveParams

__all__ = ["TrialCase", "TrialRow", "size_errors"]


@dataclass(frozen=True)
class TrialCase:
    """One fault at one size, as a change of the healthy valve.

    Attributes
    ----------
    label : str
        Row name in the tables (``'friction 5 -> 10 %'``).
    kind : str
        The hypothesis kind that is correct for it (``'healthy'`` for no fault).
    size : float or None
        True size in the hypothesis's unit (see :data:`HYPOTHESES`).
    params : ValveParams
        The faulty valve.
    offset_kpa, bias, gain : float
        Input offset (kPa), position-sensor bias (fraction of stroke) and gain.
    issue : bool
        True for the cases of the headline list (the headline rates).
    ramp : bool
        True for a fault that ramps over the record from the healthy valve to full size
        (:func:`~valvewatch.diagnosis._ramp_trials.ramp_cases`).
    rate : float or None
        A ramp's true rate, the size's unit per hour.
    """

    label: str
    kind: str
    size: float | None
    params: ValveParams
    offset_kpa: float = 0.0
    bias: float = 0.0
    gain: float = 1.0
    issue: bool = True
    ramp: bool = False
    rate: float | None = None


@dataclass(frozen=True)
class TrialRow:
    """One diagnosed trial."""

    valve: str
    case: str
    kind: str
    issue: bool
    trial: int
    best: str
    group: tuple[str, ...]
    unknown: bool
    size_true: float | None
    size_estimate: float | None
    interval: tuple[float, float] | None
    residual_ratio: float
    seconds: float
    onset_true: int | None = None
    onset_estimate: int | None = None
    mode: str = "constant"
    rate_true: float | None = None
    rate_estimate: float | None = None


def size_errors(rows: Sequence[TrialRow]) -> tuple[list[float], list[bool]]:
    """The size-estimation errors of ``rows`` (in the fault's unit) and, for each row with
    an interval, whether it holds the true size."""
    err = [
        abs(r.size_estimate - r.size_true)
        for r in rows
        if r.size_estimate is not None and r.size_true is not None
    ]
    cov = [
        r.interval[0] <= r.size_true <= r.interval[1]
        for r in rows
        if r.interval is not None and r.size_true is not None
    ]
    return err, cov
