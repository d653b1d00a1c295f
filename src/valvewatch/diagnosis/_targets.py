"""What the physical detector is asked to see, and what a healthy valve may differ by.

:class:`FaultTarget` is the smallest fault of a kind that a window must be able to show
(:data:`DEFAULT_TARGETS`: friction 5 -> 7 %, -3 kPa, stroke time 2 -> 3 s, time
constant 1 -> 2 s); :class:`HealthyTolerance` the drift of a healthy valve, plus the
identification's uncertainty, that no window may call a fault. Both give the healthy valve's
:class:`~valvewatch.diagnosis.Candidate` with the change, for the signatures of
:class:`~valvewatch.diagnosis.PhysicalDetector`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .._errors import ParameterError
from ._forward import Candidate
from ._identify import PhysicalFit

__all__ = [
    "DEFAULT_TARGETS",
    "MAX_LOG_TOLERANCE",
    "TARGET_KINDS",
    "FaultTarget",
    "HealthyTolerance",
]

TARGET_KINDS = ("friction", "pressure_offset", "stroke_time", "time_constant", "sensor_bias")
#: Largest relative tolerance of a time (stroke time, time constant), in ln: a factor 2.
MAX_LOG_TOLERANCE = math.log(2.0)


@dataclass(frozen=True)
class FaultTarget:
    """The smallest fault of a kind the detector is asked to see.

    Parameters
    ----------
    kind : str
        ``'friction'`` (``size``: added friction, fraction of stroke), ``'pressure_offset'``
        (added input offset, fraction of the input span), ``'stroke_time'`` and
        ``'time_constant'`` (factor on the healthy value), ``'sensor_bias'`` (added reading,
        fraction of stroke).
    size : float
        See ``kind``.
    name : str, optional
        The key of this target in the results (default: the kind); several targets of one
        kind need names of their own (``'friction 5->10 %'``).
    """

    kind: str
    size: float
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in TARGET_KINDS:
            raise ParameterError(
                f"The 'kind' of FaultTarget must be one of {TARGET_KINDS}. Got {self.kind!r}."
            )
        ok = isinstance(self.size, int | float) and math.isfinite(self.size) and self.size != 0
        if not ok or (self.kind in ("stroke_time", "time_constant") and self.size <= 0):
            raise ParameterError(
                f"The 'size' of FaultTarget must be non-zero (a positive "
                f"factor for a time). Got {self.size!r}."
            )
        if not self.name:
            object.__setattr__(self, "name", self.kind)  # fmt: skip

    def candidate(self, fit: PhysicalFit) -> Candidate:
        """The healthy valve with this fault."""
        p, o = fit.params, fit.offset
        if self.kind == "friction":
            return Candidate(replace(p, friction=min(max(p.friction + self.size, 0.0), 0.99)), o)
        if self.kind == "pressure_offset":
            return Candidate(p, o + self.size)
        if self.kind == "stroke_time":
            return Candidate(replace(p, stroke_time_s=p.stroke_time_s * self.size), o)
        if self.kind == "time_constant":
            return Candidate(replace(p, time_constant_s=p.time_constant_s * self.size), o)
        return Candidate(p, o, bias=self.size)


#: friction 5 -> 7 %, -3 kPa on 20..100 kPa, stroke time 2 -> 3 s, time constant 1 -> 2 s.
DEFAULT_TARGETS = (
    FaultTarget("friction", 0.02),
    FaultTarget("pressure_offset", -3.0 / 80.0),
    FaultTarget("stroke_time", 1.5),
    FaultTarget("time_constant", 2.0),
)


@dataclass(frozen=True)
class HealthyTolerance:
    """What a healthy valve may differ from its identified model by, without being faulty.

    Parameters
    ----------
    friction : float
        Drift of the friction, fraction of stroke (+-; half a percent a day).
    offset : float
        Drift of the input offset, fraction of the input span.
    stroke_time, time_constant : float
        Relative drift of the two times.
    standard_errors : float
        Plus this many standard errors of each identified parameter (times: at most a
        factor 2 in all).
    """

    friction: float = 0.005
    offset: float = 0.0
    stroke_time: float = 0.0
    time_constant: float = 0.0
    standard_errors: float = 2.0

    def __post_init__(self) -> None:
        for name in ("friction", "offset", "stroke_time", "time_constant", "standard_errors"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ParameterError(
                    f"The '{name}' of HealthyTolerance must be a number >= 0. Got {v!r}."
                )

    def candidates(self, fit: PhysicalFit) -> dict[str, tuple[Candidate, Candidate]]:
        """Per parameter, the healthy valve at either edge of its tolerance."""
        p, o, z = fit.params, fit.offset, self.standard_errors
        df = self.friction + z * fit.friction_se
        do = self.offset + z * fit.offset_se
        lts = min(math.log1p(self.stroke_time) + z * fit.stroke_time_se_s / p.stroke_time_s,
                  MAX_LOG_TOLERANCE)  # fmt: skip
        ltc = min(math.log1p(self.time_constant) + z * fit.time_constant_se_s
                  / p.time_constant_s, MAX_LOG_TOLERANCE)  # fmt: skip
        f_lo, f_hi = max(p.friction - df, 0.0), min(p.friction + df, 0.99)

        def times(name: str, log_tol: float) -> tuple[Candidate, Candidate]:
            v = getattr(p, name)
            up = Candidate(replace(p, **{name: v * math.exp(log_tol)}), o)
            return up, Candidate(replace(p, **{name: v * math.exp(-log_tol)}), o)

        return {
            "friction": (Candidate(replace(p, friction=f_hi), o),
                         Candidate(replace(p, friction=f_lo), o)),
            "offset": (Candidate(p, o + do), Candidate(p, o - do)),
            "stroke_time": times("stroke_time_s", lts),
            "time_constant": times("time_constant_s", ltc),
        }  # fmt: skip
