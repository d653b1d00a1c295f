"""Parameters of the paper's first-principles valve."""

from __future__ import annotations

from dataclasses import dataclass

from .._errors import check_param
from .._validation import is_finite_real as _finite

__all__ = ["ValveParams"]


@dataclass(frozen=True)
class ValveParams:
    """The paper's Appendix A valve: stroke time, time constant, Coulomb friction.

    Parameters
    ----------
    stroke_time_s : float
        Time for a full stroke under velocity-limited motion, s (paper: 2 s).
    time_constant_s : float
        Time constant of the first-order motion for small changes, s (paper: 1 s).
    friction : float
        Coulomb friction as a fraction of the stroke: the demand-position error
        below which the stem does not move (paper: 0.05).
    input_low_kpa, input_high_kpa : float
        Actuator pressure that demands 0 and 100 % of stroke (paper: 20..100 kPa).
    """

    stroke_time_s: float = 2.0
    time_constant_s: float = 1.0
    friction: float = 0.05
    input_low_kpa: float = 20.0
    input_high_kpa: float = 100.0

    def __post_init__(self) -> None:
        o = "ValveParams"
        for name in ("stroke_time_s", "time_constant_s"):
            v = getattr(self, name)
            check_param(o, name, _finite(v) and v > 0, "a positive number of seconds", v)
        f = self.friction
        check_param(o, "friction", _finite(f) and 0 <= f < 1, "a fraction in [0, 1)", f)
        for name in ("input_low_kpa", "input_high_kpa"):
            v = getattr(self, name)
            check_param(o, name, _finite(v), "a finite pressure in kPa", v)
        check_param(
            o,
            "input_high_kpa",
            self.input_high_kpa > self.input_low_kpa,
            f"greater than input_low_kpa ({self.input_low_kpa})",
            self.input_high_kpa,
        )

    @property
    def input_span_kpa(self) -> float:
        """Width of the input pressure range, kPa."""
        return self.input_high_kpa - self.input_low_kpa
