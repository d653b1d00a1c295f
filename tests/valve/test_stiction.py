"""The data-driven stiction models against their definitions: a slow ramp up and down."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.valve import (
    STICTION_MODELS,
    ChoudhuryState,
    HeState,
    choudhury_state,
    choudhury_step,
    he_state,
    he_step,
    stiction_response,
)

STEP = 0.01  # % of OP per sample on the slow ramps


def _triangle(lo: float = 30.0, hi: float = 70.0, cycles: int = 3) -> np.ndarray:
    up = np.arange(lo, hi, STEP)
    down = np.arange(hi, lo, -STEP)
    return np.concatenate([np.concatenate([up, down]) for _ in range(cycles)] + [[lo]])


def _last_top_reversal(op: np.ndarray) -> int:
    """Index of the last sample where the OP turns from rising to falling."""
    d = np.diff(op)
    turns = np.flatnonzero((d[:-1] > 0) & (d[1:] < 0)) + 1
    return int(turns[-1])


def _breakaway(op: np.ndarray, pos: np.ndarray, start: int) -> tuple[float, float]:
    """From ``start``: the OP travel until the valve first moves, and that first move."""
    moved = np.flatnonzero(pos[start + 1 :] != pos[start])
    k = start + 1 + int(moved[0])
    return abs(op[k] - op[start]), pos[k] - pos[k - 1]


SIZES = [(4.0, 2.0), (6.0, 0.0), (3.0, 3.0), (8.0, 1.5), (2.0, 4.0)]


@pytest.mark.parametrize(("s", "j"), SIZES)
def test_a_reversal_needs_s_of_op_travel_and_slips_by_j(s, j):
    op = _triangle()
    pos = stiction_response(op, s, j)
    top = _last_top_reversal(op)
    travel, jump = _breakaway(op, pos, top)
    assert travel == pytest.approx(s, abs=1.5 * STEP)
    # the valve moves down by J (plus at most one ramp step of overshoot)
    assert -jump == pytest.approx(j, abs=1.5 * STEP)


@pytest.mark.parametrize(("s", "j"), SIZES)
def test_he_reverses_when_the_force_passes_static_friction(s, j):
    """He's valve may stop anywhere on a stair at the top: it reverses once the OP is
    ``fs = (S + J) / 2`` below where it stands, which is S to S + J below the top."""
    op = _triangle()
    pos = stiction_response(op, s, j, model="he")
    top = _last_top_reversal(op)
    travel, jump = _breakaway(op, pos, top)
    assert travel == pytest.approx(op[top] - pos[top] + 0.5 * (s + j), abs=1.5 * STEP)
    assert s - 1.5 * STEP <= travel <= s + j + 1.5 * STEP
    assert -jump == pytest.approx(j, abs=1.5 * STEP)


@pytest.mark.parametrize(("s", "j"), SIZES)
def test_choudhury_follows_the_op_at_half_the_deadband_while_moving(s, j):
    op = _triangle()
    pos = stiction_response(op, s, j)
    top = _last_top_reversal(op)
    d = np.diff(op)
    rising = np.flatnonzero(d[: top - 1] > 0) + 1
    moving_up = rising[np.diff(pos)[rising - 1] > 0]
    assert moving_up.size > 0.5 * rising.size
    np.testing.assert_allclose(pos[moving_up], op[moving_up] - 0.5 * (s - j), atol=1e-9)


@pytest.mark.parametrize(("s", "j"), [(4.0, 2.0), (3.0, 3.0), (8.0, 1.5)])
def test_he_moves_in_a_staircase_of_slip_jumps(s, j):
    op = np.arange(30.0, 70.0, STEP)
    pos = stiction_response(op, s, j, model="he")
    steps = np.diff(pos)[np.diff(pos) != 0]
    assert steps.size >= 3
    np.testing.assert_allclose(steps, j, atol=1.5 * STEP)


@pytest.mark.parametrize("model", STICTION_MODELS)
def test_no_slip_jump_is_a_pure_deadband(model):
    s = 5.0
    op = _triangle()
    pos = stiction_response(op, s, 0.0, model=model)
    assert np.max(np.abs(np.diff(pos))) <= STEP + 1e-9
    # the width of the OP-position loop is the deadband
    top = _last_top_reversal(op)
    k_up = top - round(20 / STEP)  # OP 50 on the way up
    k_down = top + round(20 / STEP)  # OP 50 on the way down
    assert op[k_up] == pytest.approx(op[k_down])
    assert pos[k_down] - pos[k_up] == pytest.approx(s, abs=1e-9)


@pytest.mark.parametrize("model", STICTION_MODELS)
def test_slip_jump_equal_to_size_is_pure_stick_slip(model):
    s = 4.0
    op = _triangle()
    pos = stiction_response(op, s, s, model=model)
    top = _last_top_reversal(op)
    travel, jump = _breakaway(op, pos, top)
    if model == "choudhury":  # He's valve: S to 2 S (see the test of its reversal)
        assert travel == pytest.approx(s, abs=1.5 * STEP)
    assert -jump == pytest.approx(s, abs=1.5 * STEP)
    # no deadband: after a slip the valve is where the OP is
    k = top + 1 + int(np.flatnonzero(pos[top + 1 :] != pos[top])[0])
    assert pos[k] == pytest.approx(op[k])


finite_op = st.lists(st.floats(-50, 150, allow_nan=False), min_size=1, max_size=200)


@settings(max_examples=60, deadline=None)
@given(op=finite_op)
def test_no_stiction_is_a_linear_valve(op):
    expected = np.clip(np.asarray(op), 0.0, 100.0)
    for model in STICTION_MODELS:
        np.testing.assert_array_equal(stiction_response(op, 0.0, 0.0, model=model), expected)


@settings(max_examples=60, deadline=None)
@given(op=finite_op, s=st.floats(0, 30), j=st.floats(0, 30), p0=st.floats(-10, 110))
def test_the_position_stays_within_the_travel_limits(op, s, j, p0):
    for model in STICTION_MODELS:
        pos = stiction_response(op, s, j, model=model, position0_pct=p0)
        assert pos.shape == (len(op),)
        assert np.all((pos >= 0.0) & (pos <= 100.0))


@settings(max_examples=40, deadline=None)
@given(op=finite_op, s=st.floats(0, 20), j=st.floats(0, 20))
def test_a_valve_never_moves_against_the_op(op, s, j):
    """Choudhury's valve moves the way the OP just moved; He's moves towards the OP."""
    x = np.clip(np.asarray(op), 0.0, 100.0)
    for model in STICTION_MODELS:
        pos = stiction_response(op, s, j, model=model)
        dp, dx = np.diff(pos), np.diff(x)
        if model == "choudhury":
            assert np.all(dp * dx >= 0.0)
        else:  # He's valve moves towards where the OP is now, whatever it did last
            assert np.all((x[1:] - pos[:-1]) * dp >= 0.0)


@settings(max_examples=40, deadline=None)
@given(op=finite_op, s=st.floats(0, 20), j=st.floats(0, 20))
def test_the_compiled_loop_equals_stepping_and_the_pure_python_step(op, s, j):
    whole_c = stiction_response(op, s, j, model="choudhury")
    whole_h = stiction_response(op, s, j, model="he")
    cs = choudhury_state(op[0], size_pct=s, slip_jump_pct=j)
    hs = he_state(op[0], size_pct=s, slip_jump_pct=j)
    cp, hp = cs, hs
    for k, x in enumerate(op):
        cs, yc = choudhury_step(cs, x, s, j)
        hs, yh = he_step(hs, x, s, j)
        cp, ycp = choudhury_step.py_func(cp, x, s, j)
        hp, yhp = he_step.py_func(hp, x, s, j)
        assert yc == whole_c[k] == ycp == cs.position_pct
        assert yh == whole_h[k] == yhp == hs.position_pct
    assert isinstance(cs, ChoudhuryState)
    assert isinstance(hs, HeState)


@numba.njit
def _loop_in_compiled_code(op, s, j):
    """A compiled caller, as a closed-loop simulator is: the steps are usable from numba."""
    cs = ChoudhuryState(op[0], op[0], 0.0, 1.0, op[0] - 0.5 * (s + j), op[0] + 0.5 * (s + j))
    hs = HeState(op[0])
    out = np.empty((2, op.size))
    for k in range(op.size):
        cs, out[0, k] = choudhury_step(cs, op[k], s, j)
        hs, out[1, k] = he_step(hs, op[k], s, j)
    return out


def test_the_steps_are_callable_from_compiled_code():
    op = _triangle(cycles=1)
    out = _loop_in_compiled_code(op, 3.0, 1.0)
    np.testing.assert_array_equal(out[0], stiction_response(op, 3.0, 1.0))
    np.testing.assert_array_equal(out[1], stiction_response(op, 3.0, 1.0, model="he"))


def test_a_noisy_op_does_not_keep_a_stuck_valve_stuck():
    """The point where the valve stuck is held, so dither smaller than S cannot reset it."""
    g = np.random.default_rng(3)
    op = np.linspace(50.0, 60.0, 2000) + g.uniform(-0.5, 0.5, 2000)
    pos = stiction_response(op, 3.0, 1.0)
    assert pos[-1] > 55.0


def test_the_resting_valve_breaks_free_at_half_of_s_plus_j_either_way():
    for direction in (1.0, -1.0):
        op = 50.0 + direction * np.arange(0.0, 5.0, STEP)
        for model in STICTION_MODELS:
            pos = stiction_response(op, 4.0, 2.0, model=model)
            travel, jump = _breakaway(op, pos, 0)
            assert travel == pytest.approx(3.0, abs=1.5 * STEP)
            assert jump * direction == pytest.approx(2.0, abs=1.5 * STEP)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"size_pct": -1.0}, "size_pct"),
        ({"slip_jump_pct": float("nan")}, "slip_jump_pct"),
        ({"size_pct": True}, "size_pct"),
        ({"slip_jump_pct": 101.0}, "slip_jump_pct"),
        ({"model": "karnopp"}, "model"),
        ({"op_pct": [[1.0, 2.0]]}, "op_pct"),
        ({"op_pct": [1.0, float("inf")]}, "op_pct"),
        ({"position0_pct": float("nan")}, "position_pct"),
    ],
)
def test_bad_arguments_are_named(kwargs, name):
    args = {"op_pct": [50.0, 51.0], "size_pct": 2.0, "slip_jump_pct": 1.0, **kwargs}
    with pytest.raises(ParameterError, match=f"'{name}'"):
        stiction_response(**args)


def test_an_empty_record_gives_an_empty_position():
    assert stiction_response([], 2.0, 1.0).shape == (0,)
