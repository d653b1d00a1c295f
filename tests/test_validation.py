"""The one validation mechanism: constraints that test and say, and the one ParameterError."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch._validation import (
    FINITE,
    AnyOf,
    Interval,
    Options,
    Predicate,
    SequenceOf,
    check,
    check_params,
    is_finite_real,
    is_int,
    is_real,
    require,
)


@pytest.mark.parametrize(
    ("constraint", "words"),
    [
        (Interval(int, 1, None), "a positive integer"),
        (Interval(int, 0, None), "an integer >= 0"),
        (Interval(int, 1, 50), "an integer 1..50"),
        (Interval(float, 0, None), "a number >= 0"),
        (Interval(float, 0, None, "neither"), "a positive number"),
        (Interval(float, 0, 1, "right"), "a fraction in (0, 1]"),
        (Interval(float, 0, 1, "neither"), "a fraction in (0, 1)"),
        (Interval(float, -1, 1), "a number in [-1, 1]"),
        (FINITE, "a finite number"),
        (Options(("hold", "linear")), "'hold' or 'linear'"),
        (Options(("a", "b", "c")), "one of 'a', 'b', 'c'"),
        (AnyOf((Options(("auto",)), Interval(int, 1, 50))), "'auto' or an integer 1..50"),
        (SequenceOf(Interval(int, 0, 200)), "a non-empty sequence of integers 0..200"),
    ],
)
def test_constraints_say_what_they_accept(constraint, words):
    assert constraint.expected == words == str(constraint)


def test_constraints_test_the_values_they_say():
    positive = Interval(int, 1, None)
    assert positive.holds(3) and positive.holds(np.int64(3))
    assert not any(positive.holds(v) for v in (0, 2.0, True, "3", None))
    frac = Interval(float, 0, 1, "right")
    assert frac.holds(1.0) and frac.holds(np.float32(0.5))
    assert not any(frac.holds(v) for v in (0.0, 1.5, math.nan, math.inf))
    assert Options((1, 2)).holds(1) and not Options((1, 2)).holds(True)
    assert SequenceOf(positive).holds([1, 2]) and not SequenceOf(positive).holds([])
    assert not SequenceOf(positive).holds(5)  # not iterable: refused, not raised
    assert AnyOf((Options(("auto",)), positive)).holds("auto")
    assert Predicate(callable, "a callable").holds(len)


@given(st.one_of(st.integers(), st.floats(allow_nan=True, allow_infinity=True), st.booleans()))
def test_the_predicates_agree_with_their_definitions(v):
    assert is_int(v) == (isinstance(v, int) and not isinstance(v, bool))
    assert is_real(v) == (not isinstance(v, bool))
    assert is_finite_real(v) == (not isinstance(v, bool) and math.isfinite(v))


def test_a_refused_value_raises_the_one_sentence_with_its_parts():
    with pytest.raises(ParameterError) as info:
        check("Ridge", "alpha", -1, Interval(float, 0, None))
    e = info.value
    assert str(e) == "The 'alpha' parameter of Ridge must be a number >= 0. Got -1 instead."
    assert (e.parameter, e.expected, e.given, e.owner, e.params) == (
        "alpha", "a number >= 0", -1, "Ridge", ("alpha",)
    )  # fmt: skip
    with pytest.raises(ParameterError, match=r"^The 'u' parameter must be finite numbers\. "):
        require(False, "u", "finite numbers", np.array([np.nan]), shown="1 NaN value")
    check(None, "alpha", 0.0, Interval(float, 0, None))  # accepted: nothing raised


def test_a_parameter_error_keeps_its_parts_across_processes():
    e = ParameterError(parameter="n", expected="a positive integer", given=0, owner="X")
    back = pickle.loads(pickle.dumps(e))
    assert str(back) == str(e) and back.parameter == "n" and back.given == 0
    assert back.params == ("n",)
    plain = pickle.loads(pickle.dumps(ParameterError("free text", params=("dt",))))
    assert str(plain) == "free text" and plain.params == ("dt",) and plain.parameter is None


def test_check_params_needs_a_constraint_for_every_parameter():
    table = {"n": Interval(int, 1, None)}
    check_params("X", {"n": 2}, table)
    with pytest.raises(ParameterError, match="'n' parameter of X"):
        check_params("X", {"n": 0}, table)
    with pytest.raises(TypeError, match="no constraint"):
        check_params("X", {"m": 1}, table)
