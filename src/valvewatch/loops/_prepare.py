"""The stretch of a loop record the methods judge, and the signals taken from it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..data import LoopRecord
from ._oscillation import Oscillation, loop_error, oscillation
from ._signals import noise_std

__all__ = ["MIN_SAMPLES", "LoopSignals", "loop_signals"]

#: Samples a stretch in automatic needs to be judged (about ten periods of a fast loop).
MIN_SAMPLES = 100


@dataclass(frozen=True, eq=False)
class LoopSignals:
    """The longest stretch in automatic of a record, as the methods use it.

    Attributes
    ----------
    op, pv : ndarray
        Controller output (% of span, or its own units) and process variable.
    sp : ndarray or None
        Setpoint.
    error : ndarray
        What the oscillation is judged on: ``SP - PV``, or the PV.
    dt : float
        Sample time, s.
    integrating : bool
        A level loop (its process integrates).
    loop_type : str or None
        The record's loop type.
    start, stop : int
        The stretch's samples in the record.
    oscillation : Oscillation
        Thornhill's test of ``error``.
    op_noise, pv_noise : float
        Standard deviation of the white part of the OP and the PV.
    """

    op: NDArray[np.float64]
    pv: NDArray[np.float64]
    sp: NDArray[np.float64] | None
    error: NDArray[np.float64]
    dt: float
    integrating: bool
    loop_type: str | None
    start: int
    stop: int
    oscillation: Oscillation
    op_noise: float
    pv_noise: float

    @property
    def n(self) -> int:
        return int(self.op.size)


def loop_signals(record: LoopRecord, integrating: bool | None = None) -> LoopSignals | None:
    """The signals of the record's longest stretch in automatic; None when it is too short.

    ``integrating`` overrides the record's loop type (True: a level loop).
    """
    seg = record.longest_segment()
    if seg is None or seg[1] - seg[0] < MIN_SAMPLES:
        return None
    a, b = seg
    op, pv = record.op[a:b], record.pv[a:b]
    sp = None if record.sp is None else record.sp[a:b]
    err, which = loop_error(pv, sp)
    integ = record.integrating if integrating is None else bool(integrating)
    return LoopSignals(
        op=op, pv=pv, sp=sp, error=err, dt=record.dt, integrating=integ,
        loop_type=record.loop_type, start=a, stop=b,
        oscillation=oscillation(err, record.dt, which),
        op_noise=noise_std(op), pv_noise=noise_std(pv),
    )  # fmt: skip
