"""The DAMADICS actuator's faults in the fault table.

The DAMADICS benchmark actuator (:mod:`valvewatch.valve.damadics`) is an actuator model of
its own: its fault inputs are the elements ``f1`` .. ``f19`` of DABLib's fault vector,
and the size of each fault is its strength, 0..1 (the benchmark's small, medium and big
abrupt faults are 0.25, 0.5 and 0.75). Registering them here makes the kinds known to
:func:`~valvewatch.valve.fault_kinds`, :func:`~valvewatch.valve.parse_fault` and
:class:`~valvewatch.valve.FaultSpec`; the paper's simulator refuses them, and the DAMADICS
simulator takes them as :class:`~valvewatch.valve.damadics.ActuatorFault` (see
:func:`actuator_fault`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ._faults import FaultKind, FaultSpec, register_actuator_model, register_fault_kind
from .damadics import DAMADICS_FAULT_KINDS, DAMADICS_FAULTS, ActuatorFault

__all__ = ["DAMADICS_MODEL", "actuator_fault"]

DAMADICS_MODEL = "damadics"

register_actuator_model(DAMADICS_MODEL, DAMADICS_FAULT_KINDS)


def _labeller(kind: str, name: str) -> Callable[[float, Any], str]:
    def label(value: float, params: Any) -> str:
        return f"{kind} ({name}) at strength {value:g}"

    return label


for _kind in DAMADICS_FAULT_KINDS:
    _row = DAMADICS_FAULTS[_kind]
    register_fault_kind(
        FaultKind(
            name=_kind,
            model=DAMADICS_MODEL,
            summary=f"DAMADICS {_kind}, {_row.name}: strength SIZE, 0..1",
            unit="strength",
            expected="a fault strength in [0, 1]",
            accepts=lambda v: 0 <= v <= 1,
            label=_labeller(_kind, _row.name),
            channel=_kind,
            amount=lambda v, p: v,
        )
    )


def actuator_fault(spec: FaultSpec, dt: float) -> ActuatorFault:
    """The DAMADICS simulator's fault for a table spec of a DAMADICS kind.

    ``spec.start_sample`` and ``spec.ramp_samples`` are read at the sample time ``dt`` (s);
    a ramp makes the fault incipient, developing over that time.

    Examples
    --------
    >>> f = actuator_fault(FaultSpec("f16", 0.5, start_sample=900), dt=1.0)
    >>> f.kind, f.strength, f.start_s, f.mode
    ('f16', 0.5, 900.0, 'abrupt')
    """
    if spec.kind not in DAMADICS_FAULTS:
        raise ValueError(f"{spec.kind!r} is not a DAMADICS fault kind")
    if spec.ramp_samples:
        return ActuatorFault(
            kind=spec.kind,
            strength=float(spec.value),
            start_s=spec.start_sample * dt,
            mode="incipient",
            ramp_s=spec.ramp_samples * dt,
        )
    return ActuatorFault(kind=spec.kind, strength=float(spec.value), start_s=spec.start_sample * dt)
