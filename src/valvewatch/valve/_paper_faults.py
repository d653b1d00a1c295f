"""The paper's valve in the fault table: its simulation channels and its fault kinds.

Channels of the paper's simulator (:func:`valvewatch.valve.simulate`); a fault's amount is
scaled by its ramp fraction (0 before it starts, up to 1 at full size) at every sample:

* ``'friction'``: added to the Coulomb friction fraction ``F``;
* ``'demand'``: added to the normalised input, the demanded position (an input offset);
* ``'position'``: added to the measured position, fraction of stroke (a sensor fault: the
  stem moves as before, the transmitter reads it wrong; the reading is not clipped to 0..1).
"""

from __future__ import annotations

from ._faults import FaultKind, register_actuator_model, register_fault_kind
from ._params import ValveParams

__all__ = ["PAPER_CHANNELS", "PAPER_MODEL"]

PAPER_MODEL = "paper"
PAPER_CHANNELS: tuple[str, ...] = ("friction", "demand", "position")

register_actuator_model(PAPER_MODEL, PAPER_CHANNELS)


def _friction_label(value: float, params: ValveParams | None) -> str:
    if params is None:
        return f"friction {100 * value:g} %"
    return f"friction {100 * params.friction:g} % -> {100 * value:g} %"


register_fault_kind(
    FaultKind(
        name="friction",
        model=PAPER_MODEL,
        summary="the Coulomb friction changes to SIZE, a fraction of stroke (e.g. 0.10)",
        unit="fraction of stroke",
        expected="a friction fraction in [0, 1)",
        accepts=lambda v: 0 <= v < 1,
        label=_friction_label,
        channel="friction",
        amount=lambda v, p: v - p.friction,
    )
)

register_fault_kind(
    FaultKind(
        name="pressure_offset",
        model=PAPER_MODEL,
        summary="SIZE kPa are added to the actuator pressure (e.g. -5)",
        unit="kPa",
        expected="a finite pressure offset in kPa",
        accepts=lambda v: True,
        label=lambda v, p: f"{v:+g} kPa input offset",
        channel="demand",
        amount=lambda v, p: v / p.input_span_kpa,
        aliases=("offset",),
    )
)

register_fault_kind(
    FaultKind(
        name="sensor_bias",
        model=PAPER_MODEL,
        summary="the position sensor reads SIZE, a fraction of stroke, too high (e.g. 0.02)",
        unit="fraction of stroke",
        expected="a bias in (-1, 1), fraction of stroke",
        accepts=lambda v: -1 < v < 1,
        label=lambda v, p: f"position sensor bias {100 * v:+g} % of stroke",
        channel="position",
        amount=lambda v, p: v,
        aliases=("bias",),
    )
)
