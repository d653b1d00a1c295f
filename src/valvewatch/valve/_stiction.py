"""Data-driven stiction models: Choudhury's two-parameter model and He's model.

Both map the controller output (OP, % of span) to the valve position (% of span) one
sample at a time, with no dynamics of their own: ``position[k]`` answers ``op[k]`` at
once (the loop's dynamics are the process's). Both take the same two parameters:

* ``size_pct`` (S): the deadband plus the stickband, the OP travel needed to move a
  valve that has stopped and must reverse;
* ``slip_jump_pct`` (J): the jump of the position when the valve breaks free.

``S = J = 0`` is a linear valve, ``J = 0`` a pure deadband (backlash) of width ``S``,
``J = S`` pure stick-slip (no deadband), ``J > S`` an overshooting valve.

**Choudhury's model** (Choudhury, Thornhill and Shah, "Modelling valve stiction",
Control Engineering Practice 13 (2005) 641-658; in the form of Choudhury, Shah and
Thornhill, *Diagnosis of Process Nonlinearities and Valve Stiction*, Springer 2008):
the valve sticks when the OP stops or reverses. A stuck valve breaks free when the OP
has moved more than ``S`` from the point where it stuck in the opposite direction, or
more than ``J`` in the direction it was moving; it then jumps to, and while moving
follows, ``op - d (S - J) / 2`` for its direction ``d``. The point where the valve stuck
is kept until it breaks free (as in Kano, Maruta, Kugemoto and Shimizu, "Practical model
and detection algorithm for valve stiction", IFAC DYCOPS 2004), so a noisy OP does not
keep a stuck valve stuck for ever.

**He's model** (He, Wang, Pottmann and Qin, "A curve fitting method for detecting
valve stiction in oscillating control loops", Ind. Eng. Chem. Res. 46 (2007)
4549-4560): the force on the stem is the OP minus the position; while it is at most
the static friction ``fs`` the valve stays, otherwise it moves to ``op - sign * fd``
with the kinetic friction ``fd``. In the two parameters, ``fs = (S + J) / 2`` and
``fd = (S - J) / 2``. Unlike Choudhury's, this valve sticks again after every slip
(``J > 0``), so a slow ramp moves it in a staircase of steps ``J``.

The OP is limited to 0..100 % and the position to the travel limits 0..100 %.

Two ways in: :func:`stiction_response` runs a whole record in one compiled loop, and
:func:`choudhury_step` / :func:`he_step` advance one sample from a state (an immutable
named tuple made by :func:`choudhury_state` / :func:`he_state`). The step functions are
numba-compiled: a compiled loop (a closed-loop simulator) may call them at every sample,
and Python may call them too.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError, check_param

__all__ = [
    "STICTION_MODELS",
    "ChoudhuryState",
    "HeState",
    "choudhury_state",
    "choudhury_step",
    "he_state",
    "he_step",
    "stiction_response",
]

#: The data-driven stiction models, by name.
STICTION_MODELS: tuple[str, ...] = ("choudhury", "he")


class ChoudhuryState(NamedTuple):
    """The state of Choudhury's model between two samples (all in % of span).

    Attributes
    ----------
    op_pct : float
        The previous OP, limited to 0..100.
    position_pct : float
        The valve position.
    direction : float
        +1 or -1: the direction the valve last moved in; 0 before it ever moved.
    stuck : float
        1.0 while the valve is stuck, 0.0 while it moves.
    slip_low_pct, slip_high_pct : float
        While stuck: the OP below which the valve breaks free downwards, and above
        which it breaks free upwards.
    """

    op_pct: float
    position_pct: float
    direction: float
    stuck: float
    slip_low_pct: float
    slip_high_pct: float


class HeState(NamedTuple):
    """The state of He's model between two samples: the valve position, % of span."""

    position_pct: float


@numba.njit(cache=True, inline="always")
def _limit(x: float) -> float:
    return 0.0 if x < 0.0 else (100.0 if x > 100.0 else x)


@numba.njit(cache=True)
def choudhury_step(
    state: ChoudhuryState, op_pct: float, size_pct: float, slip_jump_pct: float
) -> tuple[ChoudhuryState, float]:
    """Advance Choudhury's model by one sample.

    Parameters
    ----------
    state : ChoudhuryState
        The state after the previous sample (:func:`choudhury_state` for the first).
    op_pct : float
        The controller output at this sample, % (limited to 0..100).
    size_pct, slip_jump_pct : float
        S and J, % of span (not checked here: :func:`choudhury_state` checks them).

    Returns
    -------
    state : ChoudhuryState
        The new state.
    position_pct : float
        The valve position at this sample, % of span.

    Examples
    --------
    A valve at rest at 50 % breaks free once the OP has risen more than
    ``(S + J) / 2 = 3``, then follows the OP ``(S - J) / 2 = 1`` behind it:

    >>> s = choudhury_state(50.0, size_pct=4.0, slip_jump_pct=2.0)
    >>> positions = []
    >>> for op in (52.0, 53.0, 54.0, 55.0, 56.0):
    ...     s, pos = choudhury_step(s, op, 4.0, 2.0)
    ...     positions.append(pos)
    >>> positions
    [50.0, 50.0, 53.0, 54.0, 55.0]
    """
    s, j = size_pct, slip_jump_pct
    x = _limit(op_pct)
    dx = x - state.op_pct
    sgn = 1.0 if dx > 0.0 else (-1.0 if dx < 0.0 else 0.0)
    d = state.direction
    lo, hi = state.slip_low_pct, state.slip_high_pct
    if state.stuck == 0.0:
        if sgn != 0.0 and sgn == d:
            y = _limit(x - d * 0.5 * (s - j))
            return ChoudhuryState(x, y, d, 0.0, lo, hi), y
        # the OP stopped or reversed: the valve sticks where it is
        xs = state.op_pct
        if d > 0.0:
            lo, hi = xs - s, xs + j
        else:
            lo, hi = xs - j, xs + s
    if x > hi:
        y = _limit(x - 0.5 * (s - j))
        return ChoudhuryState(x, y, 1.0, 0.0, lo, hi), y
    if x < lo:
        y = _limit(x + 0.5 * (s - j))
        return ChoudhuryState(x, y, -1.0, 0.0, lo, hi), y
    y = state.position_pct
    return ChoudhuryState(x, y, d, 1.0, lo, hi), y


@numba.njit(cache=True)
def he_step(
    state: HeState, op_pct: float, size_pct: float, slip_jump_pct: float
) -> tuple[HeState, float]:
    """Advance He's model by one sample (``fs = (S + J) / 2``, ``fd = (S - J) / 2``).

    Parameters
    ----------
    state : HeState
        The state after the previous sample (:func:`he_state` for the first).
    op_pct : float
        The controller output at this sample, % (limited to 0..100).
    size_pct, slip_jump_pct : float
        S and J, % of span (not checked here: :func:`he_state` checks them).

    Returns
    -------
    state : HeState
        The new state.
    position_pct : float
        The valve position at this sample, % of span.

    Examples
    --------
    The same OP as in :func:`choudhury_step`'s example: He's valve sticks again after
    it slipped, and moves in steps:

    >>> s = he_state(50.0, size_pct=4.0, slip_jump_pct=2.0)
    >>> positions = []
    >>> for op in (52.0, 53.0, 54.0, 55.0, 56.0):
    ...     s, pos = he_step(s, op, 4.0, 2.0)
    ...     positions.append(pos)
    >>> positions
    [50.0, 50.0, 53.0, 53.0, 53.0]
    """
    fs = 0.5 * (size_pct + slip_jump_pct)
    fd = 0.5 * (size_pct - slip_jump_pct)
    x = _limit(op_pct)
    y = state.position_pct
    force = x - y
    if force > fs:
        y = _limit(x - fd)
    elif force < -fs:
        y = _limit(x + fd)
    return HeState(y), y


def _check_params(owner: str, size_pct: float, slip_jump_pct: float) -> tuple[float, float]:
    for name, value in (("size_pct", size_pct), ("slip_jump_pct", slip_jump_pct)):
        ok = isinstance(value, int | float | np.number) and not isinstance(value, bool)
        ok = ok and math.isfinite(value) and 0.0 <= value <= 100.0
        check_param(owner, name, ok, "a number of percent of span in 0..100", value)
    return float(size_pct), float(slip_jump_pct)


def _check_pct(owner: str, name: str, value: float) -> float:
    ok = isinstance(value, int | float | np.number) and not isinstance(value, bool)
    check_param(owner, name, ok and math.isfinite(value), "a finite number (%)", value)
    return float(value)


def choudhury_state(
    op_pct: float,
    position_pct: float | None = None,
    *,
    size_pct: float,
    slip_jump_pct: float,
) -> ChoudhuryState:
    """The state of a valve at rest before its first sample, for :func:`choudhury_step`.

    The resting valve breaks free when the OP moves more than ``(S + J) / 2`` either way
    from its position (then it jumps ``J``), as He's model's valve at rest does.

    Parameters
    ----------
    op_pct : float
        The OP before the first sample, % (limited to 0..100).
    position_pct : float, optional
        The valve's position, % of span; by default the (limited) OP.
    size_pct, slip_jump_pct : float
        S and J, % of span, each in 0..100.
    """
    s, j = _check_params("choudhury_state", size_pct, slip_jump_pct)
    x = min(max(_check_pct("choudhury_state", "op_pct", op_pct), 0.0), 100.0)
    y = x if position_pct is None else _check_pct("choudhury_state", "position_pct", position_pct)
    y = min(max(y, 0.0), 100.0)
    half = 0.5 * (s + j)
    return ChoudhuryState(x, y, 0.0, 1.0, y - half, y + half)


def he_state(
    op_pct: float,
    position_pct: float | None = None,
    *,
    size_pct: float,
    slip_jump_pct: float,
) -> HeState:
    """The state of a valve at rest before its first sample, for :func:`he_step`.

    Parameters
    ----------
    op_pct : float
        The OP before the first sample, % (limited to 0..100).
    position_pct : float, optional
        The valve's position, % of span; by default the (limited) OP.
    size_pct, slip_jump_pct : float
        S and J, % of span, each in 0..100 (checked here once for the steps to come).
    """
    _check_params("he_state", size_pct, slip_jump_pct)
    x = min(max(_check_pct("he_state", "op_pct", op_pct), 0.0), 100.0)
    y = x if position_pct is None else _check_pct("he_state", "position_pct", position_pct)
    return HeState(min(max(y, 0.0), 100.0))


@numba.njit(cache=True, nogil=True)
def _run_choudhury(
    op: NDArray[np.float64], state: ChoudhuryState, s: float, j: float
) -> NDArray[np.float64]:
    out = np.empty(op.size)
    for k in range(op.size):
        state, out[k] = choudhury_step(state, op[k], s, j)
    return out


@numba.njit(cache=True, nogil=True)
def _run_he(op: NDArray[np.float64], state: HeState, s: float, j: float) -> NDArray[np.float64]:
    out = np.empty(op.size)
    for k in range(op.size):
        state, out[k] = he_step(state, op[k], s, j)
    return out


def stiction_response(
    op_pct: ArrayLike,
    size_pct: float,
    slip_jump_pct: float,
    *,
    model: str = "choudhury",
    position0_pct: float | None = None,
) -> NDArray[np.float64]:
    """The valve position that a record of controller output gives through a stiction model.

    Parameters
    ----------
    op_pct : array_like of shape (n_samples,)
        Controller output, % (limited to 0..100). Finite values.
    size_pct, slip_jump_pct : float
        S (deadband plus stickband) and J (slip jump), % of span, each in 0..100.
    model : {"choudhury", "he"}
        Which data-driven model.
    position0_pct : float, optional
        The position of the valve at rest before the first sample; by default the
        first OP (limited to 0..100).

    Returns
    -------
    ndarray of shape (n_samples,)
        Valve position, % of span; ``position[k]`` answers ``op[k]``.

    Examples
    --------
    >>> stiction_response([50, 51, 52, 53, 52, 51, 50, 49], 2.0, 1.0).tolist()
    [50.0, 50.0, 51.5, 52.5, 52.5, 52.5, 50.5, 49.5]
    """
    if model not in STICTION_MODELS:
        raise ParameterError(
            f"The 'model' parameter of stiction_response must be one of "
            f"{', '.join(STICTION_MODELS)}. Got {model!r} instead.",
            params=("model",),
        )
    op = np.asarray(op_pct, dtype=np.float64)
    if op.ndim != 1 or not np.all(np.isfinite(op)):
        raise ParameterError(
            "The 'op_pct' parameter of stiction_response must be a one-dimensional array of "
            f"finite numbers. Got shape {op.shape}"
            + ("" if op.ndim != 1 else f" with {int(np.sum(~np.isfinite(op)))} non-finite")
            + " instead.",
            params=("op_pct",),
        )
    if op.size == 0:
        return np.empty(0)
    op = np.ascontiguousarray(op)
    if model == "choudhury":
        cs = choudhury_state(
            float(op[0]), position0_pct, size_pct=size_pct, slip_jump_pct=slip_jump_pct
        )
        return _run_choudhury(op, cs, float(size_pct), float(slip_jump_pct))
    hs = he_state(float(op[0]), position0_pct, size_pct=size_pct, slip_jump_pct=slip_jump_pct)
    return _run_he(op, hs, float(size_pct), float(slip_jump_pct))
