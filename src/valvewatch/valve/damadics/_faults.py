"""The DAMADICS faults f1..f19: their table (DABLib help, Tables 3-22 and 29) and fault
specs. Everything that counts the faults (the simulator's fault vector, the Step I
scenarios, the checks) takes the count from this table.

Each fault ``fi`` enters the model as one element of the fault vector ``f = fd * fs(t)``:
the fault strength ``fs`` (0..1) times the direction ``fd`` (+1, or -1 where the element's
range is -1..1). The strength develops in time as DABLib's ``FGen`` block makes it: abrupt
(a step to ``fs`` at the start time) or incipient (a ramp from 0 reaching ``fs`` after the
development time), and ends at an optional stop time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..._errors import ParameterError, check_param
from ..._validation import is_real

__all__ = [
    "BENCHMARK_STRENGTHS",
    "DAMADICS_FAULTS",
    "DAMADICS_FAULT_KINDS",
    "FAULT_KIND_EXPECTED",
    "ActuatorFault",
    "FaultDefinition",
    "fault_signal",
]

FaultMode = Literal["abrupt", "incipient"]

#: Abrupt benchmark strengths: small, medium, big (DABLib Table 28).
BENCHMARK_STRENGTHS: dict[str, float] = {"small": 0.25, "medium": 0.5, "big": 0.75}


@dataclass(frozen=True)
class FaultDefinition:
    """One row of the DAMADICS fault table.

    Attributes
    ----------
    kind : str
        ``'f1'`` .. ``'f19'``.
    index : int
        The element of the fault vector, from 1 (the table's order).
    model : str
        The simulator the fault belongs to (``'damadics'``).
    group : str
        control valve, servomotor, positioner, or general/external.
    name : str
        Short description (DABLib Table 3).
    acts_on : str
        The model quantity the fault changes and how (DABLib's block, as implemented).
    equation : str
        The fault's simulation equation in terms of the fault element ``f``.
    signed : bool
        True when the element's range is -1..1 (a direction of -1 is allowed).
    strength_0, strength_1 : str
        What strength 0 and 1 mean.
    nature : str
        Primary nature: abrupt or slowly developing.
    benchmark_abrupt : tuple of float
        Abrupt strengths used in the benchmark's Step I scenarios (Table 29).
    benchmark_ramp_s : float or None
        Development time of the incipient scenario, s, or None when there is none.
    benchmark_direction : int
        +1, or -1 for f12, f14 and f19.
    dablib_table : str
        The DABLib help table that defines the fault.
    """

    kind: str
    index: int
    model: str
    group: str
    name: str
    acts_on: str
    equation: str
    signed: bool
    strength_0: str
    strength_1: str
    nature: str
    benchmark_abrupt: tuple[float, ...]
    benchmark_ramp_s: float | None
    benchmark_direction: int
    dablib_table: str

    @property
    def benchmark_modes(self) -> tuple[str, ...]:
        """The benchmark's scenario modes for this fault, e.g. ``('abrupt', 'incipient')``."""
        modes = ("abrupt",) if self.benchmark_abrupt else ()
        return modes + (("incipient",) if self.benchmark_ramp_s is not None else ())


_S, _M, _B = 0.25, 0.5, 0.75
_DAY, _HOUR, _QUARTER = 86400.0, 3600.0, 900.0

_ROWS: tuple[tuple, ...] = (
    # kind, group, name, acts_on, equation, signed, s0, s1, nature, abrupt, ramp, dir, table
    ("f1", "control valve", "valve clogging",
     "upper rod travel bound Hb (the valve cannot close beyond it)",
     "Hb = Hb0 (1 - f)", False, "no fault", "no movement", "abrupt",
     (_S, _M, _B), None, 1, "Table 4"),
    ("f2", "control valve", "valve plug or valve seat sedimentation",
     "upper travel bound, plug position seen by the flow, and Kvr",
     "Hb = Hb0 (1 - 0.2 f); Xf = X + 0.2 f; Kvr = Kvr0 (1 - 0.2 f)", False,
     "no sedimentation", "advanced sedimentation", "slowly developing",
     (_B,), _DAY, 1, "Table 5"),
    ("f3", "control valve", "valve plug or valve seat erosion",
     "upper travel bound, plug position seen by the flow, and Kvr",
     "Hb = Hb0 (1 + 0.1 f); Xf = X - 0.1 f; Kvr = Kvr0 (1 + 0.1 f)", False,
     "no erosion", "advanced erosion", "slowly developing", (), _DAY, 1, "Table 6"),
    ("f4", "control valve", "increased valve or bushing friction",
     "width of the friction dead band (hysteresis) of the rod",
     "Db = max(0, stroke (0.01 + f))", True, "-1 no friction, 0 unchanged",
     "advanced friction", "slowly developing", (), _HOUR, 1, "Table 7"),
    ("f5", "control valve", "external leakage (leaky bushing, covers, terminals)",
     "flow leaving the valve", "F = F0 (1 - 0.05 f)", False, "no leakage",
     "moderate leakage", "slowly developing", (), _DAY, 1, "Table 8"),
    ("f6", "control valve", "internal leakage (valve tightness)",
     "relative flow coefficient (additive: flow through the closed valve)",
     "Kvr = Kvr0 + 0.1 f", False, "no leakage", "moderate leakage", "slowly developing",
     (), _DAY, 1, "Table 9"),
    ("f7", "control valve", "medium evaporation or critical flow",
     "medium temperature T1 (and through it vapour pressure and choked flow)",
     "T1 = T1 + 200 + 100 f for f > 0", False, "no temperature change",
     "advanced evaporation", "abrupt", (_S, _M, _B), None, 1, "Table 10"),
    ("f8", "servomotor", "twisted servomotor piston rod",
     "friction dead band width, growing towards the open position",
     "Db = Db (1 + 0.5 f (1 - X))", False, "no twist", "advanced twist", "abrupt",
     (_S, _M, _B), None, 1, "Table 11"),
    ("f9", "servomotor", "servomotor housing or terminals tightness",
     "air leaking out of the chamber", "m_leak = 0.1 f 2e-6 sqrt(Ps) kg/s", False,
     "no loss of tightness", "advanced loss of tightness", "slowly developing",
     (), _DAY, 1, "Table 12"),
    ("f10", "servomotor", "servomotor diaphragm perforation",
     "air leaking out of the chamber and effective diaphragm area",
     "m_leak = 0.1 f 2e-6 sqrt(Ps) kg/s; Ae = Ae0 (1 - f)", False, "no perforation",
     "advanced perforation", "abrupt", (_S, _M, _B), None, 1, "Table 13"),
    ("f11", "servomotor", "servomotor spring fault", "spring force",
     "Fs = Fs0 (1 - f)", False, "no spring fault", "advanced fault", "abrupt",
     (_B,), _DAY, 1, "Table 14"),
    ("f12", "positioner", "electro-pneumatic transducer fault",
     "E/P transducer output (air valve opening)", "CVP = clip(CVP0 (1 - f), -1, 1)", True,
     "no fault", "+/-1 cancels the right/left half of the E/P characteristic", "abrupt",
     (_S, _M, _B), None, -1, "Table 15"),
    ("f13", "positioner", "rod displacement (stem position) sensor fault",
     "position measurement used by the positioner and reported as X'",
     "Xm = X (1 + 1.25 f)", True, "no fault", "+/-1 advanced", "abrupt",
     (_S, _M, _B), _QUARTER, 1, "Table 16"),
    ("f14", "positioner", "pressure sensor fault", "measured chamber pressure Ps'",
     "Ps' = clip(Ps' (1 - f), 0, 1)", True, "no fault", "+/-1 advanced", "abrupt",
     (_S, _M, _B), None, -1, "Table 17"),
    ("f15", "positioner", "positioner feedback fault (broken clearance spring)",
     "backlash in the positioner's feedback lever", "Ds = stroke f", False, "no backlash",
     "advanced", "abrupt", (_B,), None, 1, "Table 18"),
    ("f16", "general/external", "positioner supply pressure drop",
     "positioner supply pressure Pz", "Pz = Pz0 (1 - f)", False, "no drop",
     "supply pressure drops to 0", "abrupt", (_S, _M, _B), None, 1, "Table 19"),
    ("f17", "general/external", "unexpected pressure change across the valve",
     "valve inlet (f < 0) or outlet (f > 0) pressure",
     "P2 = P2 (1 - f) for f > 0; P1 = P1 (1 + f) for f < 0", True, "no change",
     "+1: P2 = 0, -1: P1 = 0", "abrupt", (_B,), _HOUR, 1, "Table 20"),
    ("f18", "general/external", "fully or partly opened bypass valves",
     "bypass valve opening (flow added to the valve's)", "Xb = 1 - f", False, "closed",
     "fully open", "abrupt", (_S, _M, _B), _DAY, 1, "Table 21"),
    ("f19", "general/external", "flow rate sensor fault", "measured flow F'",
     "F' = clip(F' (1 - f), 0, 1)", True, "no fault", "+/-1 advanced", "abrupt",
     (_S, _M, _B), None, -1, "Table 22"),
)  # fmt: skip

#: The fault table, ``'f1'`` .. ``'f19'``, in order.
DAMADICS_FAULTS: dict[str, FaultDefinition] = {
    r[0]: FaultDefinition(
        kind=r[0],
        index=int(r[0][1:]),
        model="damadics",
        group=r[1],
        name=r[2],
        acts_on=r[3],
        equation=r[4],
        signed=r[5],
        strength_0=r[6],
        strength_1=r[7],
        nature=r[8],
        benchmark_abrupt=r[9],
        benchmark_ramp_s=r[10],
        benchmark_direction=r[11],
        dablib_table=r[12],
    )
    for r in _ROWS
}

#: ``('f1', ..., 'f19')``.
DAMADICS_FAULT_KINDS: tuple[str, ...] = tuple(DAMADICS_FAULTS)
#: What a fault kind must be, as the checks say it (``"one of 'f1'..'f19'"``).
FAULT_KIND_EXPECTED = f"one of {DAMADICS_FAULT_KINDS[0]!r}..{DAMADICS_FAULT_KINDS[-1]!r}"


def _num(x: object) -> bool:
    """A real number that is not NaN (infinite allowed: the checks bound it themselves)."""
    return is_real(x) and not math.isnan(x)  # type: ignore[arg-type]


@dataclass(frozen=True)
class ActuatorFault:
    """One fault injected into the DAMADICS actuator.

    Parameters
    ----------
    kind : str
        ``'f1'`` .. ``'f19'`` (see :data:`DAMADICS_FAULTS`).
    strength : float
        Fault strength ``fs``, 0..1: the benchmark's abrupt small/medium/big are 0.25, 0.5,
        0.75; its incipient faults reach 1. For an incipient fault the strength reached at
        the end of the ramp.
    start_s : float
        Time at which the fault starts, s (the benchmark's ``t_from`` is 900 s).
    mode : {'abrupt', 'incipient'}
        Abrupt: a step to ``strength`` at ``start_s``. Incipient: a linear ramp from 0 that
        reaches ``strength`` after ``ramp_s``.
    ramp_s : float, optional
        Development time of an incipient fault, s; by default the benchmark's for this fault
        (86400, 3600 or 900 s). Not allowed with ``mode='abrupt'``.
    direction : {1, -1}, optional
        Sign of the fault element; by default the benchmark's (-1 for f12, f14, f19). -1 is
        allowed only for faults whose element ranges over -1..1.
    stop_s : float
        Time at which the fault ends, s (``inf``: never).
    """

    kind: str
    strength: float
    start_s: float = 0.0
    mode: FaultMode = "abrupt"
    ramp_s: float | None = None
    direction: int | None = None
    stop_s: float = math.inf

    def __post_init__(self) -> None:
        o = "ActuatorFault"
        check_param(o, "kind", self.kind in DAMADICS_FAULTS, FAULT_KIND_EXPECTED, self.kind)
        d = DAMADICS_FAULTS[self.kind]
        s = self.strength
        check_param(o, "strength", _num(s) and 0 <= s <= 1, "a fault strength in 0..1", s)
        check_param(
            o, "start_s", _num(self.start_s) and math.isfinite(self.start_s), "finite", self.start_s
        )
        check_param(
            o, "mode", self.mode in ("abrupt", "incipient"), "'abrupt' or 'incipient'", self.mode
        )
        if self.mode == "abrupt":
            check_param(o, "ramp_s", self.ramp_s is None, "None for an abrupt fault", self.ramp_s)
        else:
            r = self.effective_ramp_s
            if r is None:
                raise ParameterError(
                    parameter="ramp_s",
                    expected=f"given for an incipient {self.kind}: the benchmark defines no "
                    f"incipient {self.kind}",
                    given=None,
                    owner="ActuatorFault",
                )
            check_param(o, "ramp_s", _num(r) and 0 < r < math.inf, "a positive time in s", r)
        if self.direction is not None:
            allowed = (1, -1) if d.signed else (1,)
            check_param(o, "direction", self.direction in allowed, f"one of {allowed}",
                        self.direction)  # fmt: skip
        check_param(
            o, "stop_s", _num(self.stop_s) and self.stop_s > self.start_s,
            f"a time after start_s ({self.start_s})", self.stop_s,
        )  # fmt: skip

    @property
    def definition(self) -> FaultDefinition:
        """The fault's row of the table."""
        return DAMADICS_FAULTS[self.kind]

    @property
    def index(self) -> int:
        """Element of the fault vector, from 1 (see :attr:`FaultDefinition.index`)."""
        return DAMADICS_FAULTS[self.kind].index

    @property
    def effective_direction(self) -> int:
        """``direction``, or the benchmark's direction of this fault."""
        if self.direction is not None:
            return self.direction
        return DAMADICS_FAULTS[self.kind].benchmark_direction

    @property
    def effective_ramp_s(self) -> float:
        """Development time, s: 0 for an abrupt fault."""
        if self.mode == "abrupt":
            return 0.0
        if self.ramp_s is not None:
            return float(self.ramp_s)
        r = DAMADICS_FAULTS[self.kind].benchmark_ramp_s
        return r  # type: ignore[return-value]

    def strength_at(self, t_s: ArrayLike) -> NDArray[np.float64]:
        """Fault strength ``fs(t)`` (0..strength) at times ``t_s``."""
        return np.abs(fault_signal(self, t_s))

    def describe(self) -> str:
        """A short label, e.g. ``'f16 0.5 abrupt from 900 s'``."""
        text = f"{self.kind} {self.strength:g} {self.mode}"
        if self.mode == "incipient":
            text += f" over {self.effective_ramp_s:g} s"
        if self.effective_direction < 0:
            text += " (direction -1)"
        return text + f" from {self.start_s:g} s"


def fault_signal(fault: ActuatorFault, t_s: ArrayLike) -> NDArray[np.float64]:
    """The fault element ``f(t) = fd * fs(t)`` at times ``t_s`` (s), as DABLib's FGen makes it.

    Examples
    --------
    >>> fault_signal(ActuatorFault("f4", 1.0, 100.0, "incipient"), [0, 100, 1900, 9000])
    array([0. , 0. , 0.5, 1. ])
    """
    t = np.asarray(t_s, dtype=np.float64)
    ramp = fault.effective_ramp_s
    value = fault.effective_direction * fault.strength
    if ramp > 0:
        frac = np.clip((t - fault.start_s) / ramp, 0.0, 1.0)
    else:
        frac = (t >= fault.start_s).astype(np.float64)
    frac = np.where(t >= fault.stop_s, 0.0, frac)
    return value * frac
