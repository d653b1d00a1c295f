"""What a training record can show: travel, movement, reversals, spectrum, fault visibility.

:func:`excitation_report` describes a record the way a valve engineer would judge it
before trusting a model trained on it: how much of the stroke it covers and how much the
valve travelled, how often it reversed, stood still or moved at its velocity limit, where
the input's power lies against the valve's bandwidth, and (from a
:class:`~valvewatch.detection.RoutineWindows` of the same record) which share of its windows
could show each fault kind. Movement is read from a noise-free prediction of the position
when one is given (the physical model's), else from the record with a dead band of three
noise levels.

A record that cannot support a model, too little movement, is *refused*
(``report.sufficient`` False, with the reason); a weak one is *warned* about; both say what
data would do (a bump test, a longer span).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError

__all__ = ["ExcitationReport", "excitation_report"]

Array = NDArray[np.float64]

#: Below these a record cannot support a model (refused).
MIN_SPAN = 0.02
MIN_MOVING = 0.005
#: Below these it is warned about.
WARN_SPAN = 0.2
WARN_REVERSALS = 10
WARN_CAN_SHOW = 0.5


@dataclass(frozen=True)
class ExcitationReport:
    """What a record can show (see the module notes). Fractions are shares of samples.

    Attributes
    ----------
    travel_band : (float, float)
        0.5 % and 99.5 % quantiles of the position, fraction of stroke.
    travel_strokes : float
        Total travel, in full strokes.
    reversals : int
        Changes of the direction of travel.
    standstill, rate_limited : float
        Shares of the samples in which the valve stands still and moves at its velocity
        limit (None when the stroke time is not known).
    input_power_above_bandwidth : float or None
        Share of the centred input's power at frequencies above a tenth of the valve's
        bandwidth ``1 / (2 pi Tc)`` (None when the time constant is not known).
    input_median_frequency_hz : float
        Frequency below which half of the centred input's power lies.
    can_show : dict of str to float
        Per fault kind, the share of windows that could show it (empty if not judged).
    sufficient : bool
        False: the record cannot support a model.
    messages : tuple of str
        Why it is refused, or what is weak in it and what data would help.
    """

    travel_band: tuple[float, float]
    travel_strokes: float
    reversals: int
    standstill: float
    rate_limited: float | None
    input_power_above_bandwidth: float | None
    input_median_frequency_hz: float
    can_show: dict[str, float] = field(default_factory=dict)
    sufficient: bool = True
    messages: tuple[str, ...] = ()

    @property
    def span(self) -> float:
        """Width of the travel band, fraction of stroke."""
        return self.travel_band[1] - self.travel_band[0]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict of every field."""
        return {
            "travel_band": list(self.travel_band), "travel_strokes": self.travel_strokes,
            "reversals": self.reversals, "standstill": self.standstill,
            "rate_limited": self.rate_limited,
            "input_power_above_bandwidth": self.input_power_above_bandwidth,
            "input_median_frequency_hz": self.input_median_frequency_hz,
            "can_show": dict(self.can_show), "sufficient": self.sufficient,
            "messages": list(self.messages),
        }  # fmt: skip

    def describe(self) -> str:
        """Lines for a training report."""
        lo, hi = self.travel_band
        lines = [
            f"travel {100 * lo:.0f}..{100 * hi:.0f} % of stroke, {self.travel_strokes:.1f} full "
            f"strokes in all, {self.reversals} reversals; standing still "
            f"{100 * self.standstill:.0f} % of the time"
            + (f", at the velocity limit {100 * self.rate_limited:.1f} %"
               if self.rate_limited is not None else ""),
        ]  # fmt: skip
        if self.input_power_above_bandwidth is not None:
            lines.append(
                f"input: {100 * self.input_power_above_bandwidth:.1f} % of its power above a "
                f"tenth of the valve's bandwidth; median frequency "
                f"{self.input_median_frequency_hz:.3g} Hz"
            )
        if self.can_show:
            lines.append("windows that could show: " + ", ".join(
                f"{k} {100 * v:.0f} %" for k, v in self.can_show.items()))  # fmt: skip
        return "\n".join(lines + list(self.messages))


def _moves(p: Array, deadband: float) -> tuple[Array, int]:
    """Per-sample movement (beyond the dead band, from the last held position) and reversals."""
    if deadband < 1e-6:  # a noise-free prediction: every change is a move
        d = np.diff(p)
        nz = np.abs(d) > deadband
        s = np.sign(d[nz])
        return np.r_[0.0, nz.astype(np.float64)], int(np.count_nonzero(s[1:] != s[:-1]))
    held = float(p[0])
    direction = 0
    reversals = 0
    moving = np.zeros(p.size, bool)
    for k in range(1, p.size):
        change = float(p[k]) - held
        if abs(change) > deadband:
            sgn = 1 if change > 0 else -1
            reversals += int(direction != 0 and sgn != direction)
            direction = sgn
            held = float(p[k])
            moving[k] = True
    return moving.astype(np.float64), reversals


def _spectrum(u: Array, dt: float, corner_hz: float | None) -> tuple[float | None, float]:
    x = u - u.mean()
    if not np.any(x):
        return (0.0 if corner_hz else None), 0.0
    power = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, dt)
    c = np.cumsum(power[1:])
    median = float(f[1:][np.searchsorted(c, 0.5 * c[-1])])
    above = None if corner_hz is None else float(power[f >= 0.1 * corner_hz].sum() / power.sum())
    return above, median


def excitation_report(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    *,
    prediction: ArrayLike | None = None,
    noise_std: float = 0.002,
    stroke_time_s: float | None = None,
    time_constant_s: float | None = None,
    can_show: dict[str, float] | None = None,
) -> ExcitationReport:
    """Describe what a record can show (see the module notes).

    Parameters
    ----------
    u, y : array_like of shape (n,)
        Normalised input and recorded position.
    dt : float
        Sample time, s.
    prediction : array_like of shape (n,), optional
        Noise-free prediction of the position (movement is read from it).
    noise_std : float
        Noise of the recorded position, fraction of stroke (its dead band without a
        prediction).
    stroke_time_s, time_constant_s : float, optional
        The valve's, for the velocity-limit share and the bandwidth.
    can_show : dict of str to float, optional
        Per fault kind, the share of the record's windows that could show it.
    """
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim != 1 or ua.shape != ya.shape or ua.size < 2 or not (dt > 0):
        raise ParameterError("The 'u' and 'y' arguments must be 1-D of one length >= 2, dt > 0.")
    p = ya if prediction is None else np.asarray(prediction, dtype=np.float64)
    deadband = 3.0 * noise_std if prediction is None else 1e-9
    moving, reversals = _moves(p, deadband)
    lo, hi = (float(v) for v in np.quantile(ya, [0.005, 0.995]))
    travel = float(np.abs(np.diff(p))[moving[1:] > 0].sum())
    rate = None
    if stroke_time_s is not None:
        rate = float(np.mean(np.abs(np.diff(p)) >= 0.99 * dt / stroke_time_s))
    corner = None if time_constant_s is None else 1.0 / (2 * math.pi * time_constant_s)
    above, median = _spectrum(ua, dt, corner)
    rep = ExcitationReport((lo, hi), travel, reversals, 1.0 - float(moving.mean()), rate, above,
                           median, dict(can_show or {}))  # fmt: skip
    return _judged(rep)


def _judged(rep: ExcitationReport) -> ExcitationReport:
    msgs: list[str] = []
    sufficient = True
    if rep.span < MIN_SPAN or (1.0 - rep.standstill) < MIN_MOVING:
        sufficient = False
        msgs.append(
            f"refused: the valve hardly moves in this record (travel band {100 * rep.span:.1f} % "
            f"of stroke, moving in {100 * (1 - rep.standstill):.2f} % of samples); record a "
            "bump test (steps of 5-20 % of the output in both directions, held 30 s or more) "
            "or a longer span with setpoint changes"
        )
    else:
        if rep.span < WARN_SPAN:
            msgs.append(
                f"warning: the record covers only {100 * rep.span:.0f} % of the stroke; the "
                "model is trusted there only (windows elsewhere are outside its envelope); a "
                "longer record or setpoint changes over the operating range widen it"
            )
        if rep.reversals < WARN_REVERSALS:
            msgs.append(
                f"warning: only {rep.reversals} reversals of travel; friction is seen at "
                "reversals: a bump test up and down, or a longer record, would show it"
            )
        weak = [k for k, v in rep.can_show.items() if v < WARN_CAN_SHOW]
        if weak:
            msgs.append(
                "warning: less than half of the windows could show "
                + ", ".join(weak)
                + " (large, fast output changes show stroke time and time constant)"
            )
    return ExcitationReport(rep.travel_band, rep.travel_strokes, rep.reversals, rep.standstill,
                            rep.rate_limited, rep.input_power_above_bandwidth,
                            rep.input_median_frequency_hz, rep.can_show, sufficient,
                            tuple(msgs))  # fmt: skip
