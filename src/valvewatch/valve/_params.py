"""Parameters of the first-principles valve and the faults injected into it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from .._errors import check_param

__all__ = ["FAULT_KINDS", "FaultSpec", "ValveParams"]

FaultKind = Literal["friction", "pressure_offset"]
FAULT_KINDS: tuple[str, ...] = ("friction", "pressure_offset")


def _finite(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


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


@dataclass(frozen=True)
class FaultSpec:
    """One injected actuator fault.

    Parameters
    ----------
    kind : {'friction', 'pressure_offset'}
        ``'friction'``: the Coulomb friction fraction changes to ``value``
        (for example 0.05 -> 0.10). ``'pressure_offset'``: ``value`` kPa are
        added to the actuator input pressure (the paper's -5 and -8 kPa), as an
        I/P calibration error, a weakened spring or a partly blocked air line
        would do.
    value : float
        New friction fraction, or the pressure offset in kPa.
    start_sample : int
        First sample at which the fault acts (0: from the start).
    ramp_samples : int
        0 for an abrupt fault; otherwise the fault grows linearly and reaches
        its full size after this many samples (an incipient fault).
    """

    kind: FaultKind
    value: float
    start_sample: int = 0
    ramp_samples: int = 0

    def __post_init__(self) -> None:
        o = "FaultSpec"
        check_param(o, "kind", self.kind in FAULT_KINDS, f"one of {FAULT_KINDS}", self.kind)
        check_param(o, "value", _finite(self.value), "a finite number", self.value)
        if self.kind == "friction":
            check_param(
                o, "value", 0 <= self.value < 1, "a friction fraction in [0, 1)", self.value
            )
        for name in ("start_sample", "ramp_samples"):
            v = getattr(self, name)
            check_param(
                o,
                name,
                isinstance(v, int) and not isinstance(v, bool) and v >= 0,
                "a non-negative integer",
                v,
            )

    def describe(self) -> str:
        """A short human-readable label, e.g. ``'friction 10 %'`` or ``'-5 kPa offset'``."""
        if self.kind == "friction":
            text = f"friction {100 * self.value:g} %"
        else:
            text = f"{self.value:+g} kPa offset"
        if self.ramp_samples:
            text += f" (ramp over {self.ramp_samples} samples)"
        if self.start_sample:
            text += f" from sample {self.start_sample}"
        return text
