"""The DAMADICS benchmark's Step I: the DGen test signals and the 44 fault scenarios.

DABLib's data generator ``DGen`` drives the actuator (``Act`` block, noise enabled) with
low-frequency sine waves (its ``Sinus generator`` blocks, frequencies in Hz) and a constant
water temperature, and outputs the measurements every second:

* CV = 0.5 + 0.25 sin(2 pi 0.01 t);
* P1 = 3.5 MPa + 175 kPa sin(2 pi 0.1 t);
* P2 = 2.6 MPa + 26 kPa sin(2 pi t / pi) = 2.6 MPa + 26 kPa sin(2 t);
* T1 = 43 degC.

Its fault generator starts the fault at ``t_from`` = 900 s: abrupt, a step to 0.25, 0.5 or
0.75 (small, medium, big: ``FMFS = 0.25 FType``); incipient, a ramp to 1 over ``FFDT``:
86400 s for f2, f3, f5, f6, f9, f11, f18; 3600 s for f4, f17; 900 s for f13 (its mask code);
the direction is -1 for f12, f14 and f19. DGen's pressures are A3's (3.5 and 2.6 MPa) and
would saturate the 1 MPa transducers of A1 and A2; :data:`DGEN_SIGNALS` gives those two
DGen's shape at their own operating point (our choice; the documents give none). The
allowed (fault, mode) pairs are those of DABLib help Table 29: 34 abrupt and 10 incipient
scenarios, 44 in all.

Two documents differ on the development times: the Benchmark Definition's Table 1 lists
900 / 3600 / 84000 s (and horizons 2400 / 5100 / 85500 s), DABLib help Table 28 lists
600 / 3600 / 84000 s, and DGen's mask code -- which made the benchmark's data -- uses
900 / 3600 / 86400 s. The faults here develop as DGen makes them, and each scenario's
horizon follows the Benchmark Definition's rule ``t_hor = t_from + t_fd + t_ov`` for that
development time: 1500 s abrupt, 2400 s, 5100 s, and 87900 s for the day-long ramps
(Table 1's 85500 s belongs to its 84000 s ramp).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..._errors import ParameterError, check_param
from ...valve.damadics import DAMADICS_FAULTS, FAULT_KIND_EXPECTED, ActuatorFault
from ._indices import T_FROM_S, TimeZones

__all__ = [
    "DGEN_CV",
    "DGEN_P1_PA",
    "DGEN_P2_PA",
    "DGEN_SIGNALS",
    "DGEN_T1_DEGC",
    "STEP1_SCENARIOS",
    "DamadicsScenario",
    "DgenSignals",
    "SineSignal",
    "dgen_inputs",
    "find_scenario",
]

Mode = Literal["abrupt", "incipient"]


@dataclass(frozen=True)
class SineSignal:
    """``offset + amplitude sin(2 pi frequency_hz t)`` (DABLib's ``Sinus generator``).

    Attributes
    ----------
    amplitude, offset : float
        In the signal's unit.
    frequency_hz : float
        Hz.
    """

    amplitude: float
    frequency_hz: float
    offset: float

    def __call__(self, t_s: ArrayLike) -> NDArray[np.float64]:
        """The signal at times ``t_s`` (s)."""
        t = np.asarray(t_s, dtype=np.float64)
        return self.offset + self.amplitude * np.sin(2.0 * np.pi * self.frequency_hz * t)


#: DGen's controller output CV, fraction 0..1 (mask values 0.25 | 0.01 | 0.5).
DGEN_CV = SineSignal(0.25, 0.01, 0.5)
#: DGen's valve inlet pressure P1, Pa (175000 | 0.1 | 3500000).
DGEN_P1_PA = SineSignal(175e3, 0.1, 3.5e6)
#: DGen's valve outlet pressure P2, Pa (26000 | 1/pi | 2600000).
DGEN_P2_PA = SineSignal(26e3, 1.0 / np.pi, 2.6e6)
#: DGen's water temperature T1, degC (its constant block).
DGEN_T1_DEGC = 43.0


@dataclass(frozen=True)
class DgenSignals:
    """One actuator's DGen test signals: CV, P1, P2 (sines) and a constant T1.

    Attributes
    ----------
    actuator : str
        ``'A1'``, ``'A2'`` or ``'A3'``.
    cv, p1_pa, p2_pa : SineSignal
        Controller output (fraction 0..1) and the valve's inlet and outlet pressures (Pa).
    t1_degc : float
        Medium temperature, degC.
    """

    actuator: str
    cv: SineSignal
    p1_pa: SineSignal
    p2_pa: SineSignal
    t1_degc: float

    def __call__(
        self, t_s: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
        """``(cv, p1_pa, p2_pa, t1_degc)`` at times ``t_s`` (s)."""
        t = np.asarray(t_s, dtype=np.float64)
        return self.cv(t), self.p1_pa(t), self.p2_pa(t), self.t1_degc


#: A1's and A2's pressure drop across the valve, Pa: the design drop of A1's valve (process
#: specification, Table 1: 50 kPa, for which its Kv 550 is sized; A2's Kv is derived from
#: the same drop, see ``valve.damadics.A2``).
LUBLIN_DESIGN_DROP_PA = 50e3
#: A1's and A2's outlet pressure, Pa: DGen's P2 at the same place in the 1 MPa range of
#: their transducers as A3's 2.6 MPa in its 4 MPa range (65 %).
LUBLIN_P2_PA = 0.65 * 1.0e6


def _at_drop(actuator: str, drop_pa: float, p2_pa: float, t1_degc: float) -> DgenSignals:
    """DGen's shape at another operating point: CV as DGen's; P1 = P2 + ``drop_pa``.

    The pressure swings keep their size relative to the drop across the valve (on A3, P1's
    175 kPa and P2's 26 kPa are 19.4 % and 2.9 % of its 0.9 MPa drop), so the flow and the
    flow force on the plug swing by the same fractions as on A3; the frequencies are DGen's.
    """
    a3_drop = DGEN_P1_PA.offset - DGEN_P2_PA.offset
    return DgenSignals(
        actuator,
        DGEN_CV,
        SineSignal(DGEN_P1_PA.amplitude * drop_pa / a3_drop, DGEN_P1_PA.frequency_hz,
                   p2_pa + drop_pa),
        SineSignal(DGEN_P2_PA.amplitude * drop_pa / a3_drop, DGEN_P2_PA.frequency_hz, p2_pa),
        t1_degc,
    )  # fmt: skip


#: The test signals of each actuator. A3's are DGen's own. A1's and A2's are our choice
#: (the documents give none): DGen's CV cycle, and pressures at their operating points
#: (:func:`_at_drop` with :data:`LUBLIN_DESIGN_DROP_PA` and :data:`LUBLIN_P2_PA`); T1 is the
#: thin juice's 128.3 degC entering the first evaporator (A1; process specification's heat
#: balance, Fig. 5) and 111.6 degC, the coolest juice temperature that balance gives (A2's
#: fifth stage is not in it).
DGEN_SIGNALS: dict[str, DgenSignals] = {
    "A1": _at_drop("A1", LUBLIN_DESIGN_DROP_PA, LUBLIN_P2_PA, 128.3),
    "A2": _at_drop("A2", LUBLIN_DESIGN_DROP_PA, LUBLIN_P2_PA, 111.6),
    "A3": DgenSignals("A3", DGEN_CV, DGEN_P1_PA, DGEN_P2_PA, DGEN_T1_DEGC),
}


def dgen_inputs(
    t_s: ArrayLike, actuator: str = "A3"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """DGen's actuator inputs at times ``t_s`` (s): ``(cv, p1_pa, p2_pa, t1_degc)``.

    ``actuator`` picks the operating point (:data:`DGEN_SIGNALS`; A3: DGen's own).

    Examples
    --------
    >>> cv, p1, p2, t1 = dgen_inputs([0.0, 25.0])
    >>> cv.tolist(), float(p1[0]), t1
    ([0.5, 0.75], 3500000.0, 43.0)
    >>> float(dgen_inputs([0.0], "A1")[1][0])
    700000.0
    """
    key = actuator.upper() if isinstance(actuator, str) else actuator
    if key not in DGEN_SIGNALS:
        raise ParameterError(
            f"The 'actuator' parameter must be one of {', '.join(DGEN_SIGNALS)}. "
            f"Got {actuator!r} instead."
        )
    return DGEN_SIGNALS[key](t_s)


@dataclass(frozen=True)
class DamadicsScenario:
    """One Step I scenario: a fault, its mode and strength, its development time.

    Attributes
    ----------
    fault : str
        ``'f1'`` .. ``'f19'``.
    mode : {'abrupt', 'incipient'}
    strength : float
        Abrupt: the step's strength (0.25, 0.5, 0.75). Incipient: the strength the ramp
        reaches (1).
    t_fd : float
        Development time, s (0 for abrupt).
    """

    fault: str
    mode: Mode
    strength: float
    t_fd: float

    def __post_init__(self) -> None:
        o = "DamadicsScenario"
        check_param(o, "fault", self.fault in DAMADICS_FAULTS, FAULT_KIND_EXPECTED, self.fault)
        check_param(
            o, "mode", self.mode in ("abrupt", "incipient"), "'abrupt' or 'incipient'", self.mode
        )
        ok = (self.t_fd == 0) if self.mode == "abrupt" else (self.t_fd > 0)
        check_param(o, "t_fd", ok, "0 for abrupt, > 0 for incipient", self.t_fd)

    @property
    def label(self) -> str:
        """``'f16-abrupt-0.5'``, ``'f18-incipient-1'``."""
        return f"{self.fault}-{self.mode}-{self.strength:g}"

    @property
    def zones(self) -> TimeZones:
        """The scenario's time zones (``t_hor = t_from + t_fd + t_ov``)."""
        return TimeZones.for_development(self.t_fd)

    @property
    def n_samples(self) -> int:
        """Samples at 1 s from 0 to ``t_hor`` inclusive."""
        return round(self.zones.t_hor) + 1

    def actuator_fault(self) -> ActuatorFault:
        """The fault as the simulator takes it (starting at ``t_from``, DGen's direction)."""
        if self.mode == "abrupt":
            return ActuatorFault(self.fault, self.strength, start_s=T_FROM_S)
        return ActuatorFault(
            self.fault, self.strength, start_s=T_FROM_S, mode="incipient", ramp_s=self.t_fd
        )


def _scenarios() -> tuple[DamadicsScenario, ...]:
    """DABLib help Table 29, from the fault table's benchmark columns (abrupt strengths
    and DGen's development time of each fault's incipient scenario)."""
    out: list[DamadicsScenario] = []
    for kind, d in DAMADICS_FAULTS.items():
        out.extend(DamadicsScenario(kind, "abrupt", s, 0.0) for s in d.benchmark_abrupt)
        if d.benchmark_ramp_s is not None:
            out.append(DamadicsScenario(kind, "incipient", 1.0, d.benchmark_ramp_s))
    return tuple(out)


#: The 44 Step I scenarios, by fault, abrupt small..big first.
STEP1_SCENARIOS: tuple[DamadicsScenario, ...] = _scenarios()


def find_scenario(label: str) -> DamadicsScenario:
    """The Step I scenario named ``label`` (``'f16-abrupt-0.5'``; ``'f18-incipient'`` too).

    Raises
    ------
    ParameterError
        If no scenario has that name (the message lists the spelling).
    """
    want = str(label).strip().lower()
    for s in STEP1_SCENARIOS:
        if want == s.label or (s.mode == "incipient" and want == f"{s.fault}-incipient"):
            return s
    raise ParameterError(
        f"No DAMADICS Step I scenario is called {label!r}; names are FAULT-MODE-STRENGTH, "
        f"e.g. 'f16-abrupt-0.5' or 'f18-incipient-1' ({len(STEP1_SCENARIOS)} scenarios)."
    )
