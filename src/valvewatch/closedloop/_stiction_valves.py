"""The data-driven stiction models in the loop's valve slot: Choudhury's and He's.

:func:`stiction_valve` wraps :func:`valvewatch.valve.choudhury_step` or
:func:`valvewatch.valve.he_step` (the OP in % to the position in % of span, no dynamics of
their own) as an :class:`~valvewatch.closedloop.Actuator`: the valve's position at sample
``k`` answers the controller output of that sample, as
:func:`valvewatch.valve.stiction_response` has it, and the process sees that position over
the sample. The state vector is the model's state (Choudhury's six numbers, He's position),
the parameter vector ``(S, J)`` in % of span.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ..valve import (
    STICTION_MODELS,
    ChoudhuryState,
    HeState,
    choudhury_state,
    choudhury_step,
    he_state,
    he_step,
)
from ._actuators import Actuator

__all__ = ["choudhury_loop_step", "he_loop_step", "stiction_valve"]

Array = NDArray[np.float64]


@numba.njit(cache=True)
def choudhury_loop_step(
    state: Array, prm: Array, u: float, k: int, dt: float
) -> tuple[float, float, float]:
    """One sample of Choudhury's model; the position answers this sample's output."""
    st = ChoudhuryState(state[0], state[1], state[2], state[3], state[4], state[5])
    st, pos = choudhury_step(st, 100.0 * u, prm[0], prm[1])
    state[0], state[1], state[2] = st.op_pct, st.position_pct, st.direction
    state[3], state[4], state[5] = st.stuck, st.slip_low_pct, st.slip_high_pct
    y = pos / 100.0
    return y, y, y


@numba.njit(cache=True)
def he_loop_step(
    state: Array, prm: Array, u: float, k: int, dt: float
) -> tuple[float, float, float]:
    """One sample of He's model; the position answers this sample's output."""
    st, pos = he_step(HeState(state[0]), 100.0 * u, prm[0], prm[1])
    state[0] = st.position_pct
    y = pos / 100.0
    return y, y, y


def stiction_valve(
    model: str = "choudhury",
    *,
    size_pct: float,
    slip_jump_pct: float,
    position0_pct: float | None = None,
) -> Actuator:
    """A sticky valve of a data-driven stiction model for the loop.

    Parameters
    ----------
    model : {'choudhury', 'he'}
        Which model (``valve.STICTION_MODELS``).
    size_pct, slip_jump_pct : float
        S (deadband plus stickband) and J (slip jump), % of span, each in 0..100.
    position0_pct : float, optional
        The valve's position at rest before the first sample; by default the first output.

    Examples
    --------
    >>> stiction_valve(size_pct=4.0, slip_jump_pct=2.0).label
    "Choudhury's stiction model: S 4 %, J 2 %"
    """
    if model not in STICTION_MODELS:
        raise ParameterError(
            f"The 'model' parameter must be one of {', '.join(STICTION_MODELS)}. "
            f"Got {model!r} instead.",
            params=("model",),
        )
    make, step = (choudhury_state, choudhury_loop_step) if model == "choudhury" else (
        he_state, he_loop_step)  # fmt: skip
    make(50.0, None, size_pct=size_pct, slip_jump_pct=slip_jump_pct)  # checks S and J now
    prm = np.array([float(size_pct), float(slip_jump_pct)])

    def prepare(u0: float, dt: float) -> tuple[Array, Array]:
        st = make(100.0 * u0, position0_pct, size_pct=size_pct, slip_jump_pct=slip_jump_pct)
        return prm.copy(), np.array(tuple(st), dtype=np.float64)

    who = "Choudhury's" if model == "choudhury" else "He's"
    label = f"{who} stiction model: S {size_pct:g} %, J {slip_jump_pct:g} %"
    return Actuator(model, step, prepare, label)
