"""One way to check a parameter: constraints that test a value and say what they accept.

In the style of scikit-learn's ``sklearn/utils/_param_validation.py``. A
:class:`Constraint` tests one value (:meth:`Constraint.holds`) and says in words what it
accepts (:attr:`Constraint.expected`); :func:`check` raises the one
:class:`~valvewatch.ParameterError` (parameter, expected, given) when a value breaks
it, and :func:`check_params` checks a whole table of them, as an estimator declares its
parameters' constraints once. The predicates (:func:`is_int`, :func:`is_real`,
:func:`is_finite_real`) are the one definition of "an integer", "a real number" and "a
finite real number" (never a bool) that the constraints and the hand-written checks use.

>>> check("Ridge", "alpha", 0.5, Interval(float, 0, None))
>>> try:
...     check("Ridge", "alpha", -1, Interval(float, 0, None))
... except ParameterError as e:
...     print(e, e.parameter, e.expected, e.given, sep=" | ")
The 'alpha' parameter of Ridge must be a number >= 0. Got -1 instead. | alpha | a number >= 0 | -1
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ._errors import ParameterError, check_param

__all__ = [
    "FINITE",
    "AnyOf",
    "Constraint",
    "Interval",
    "Options",
    "Predicate",
    "SequenceOf",
    "check",
    "check_param",
    "check_params",
    "is_finite_real",
    "is_int",
    "is_real",
    "require",
]

Closed = Literal["both", "left", "right", "neither"]


def is_int(v: object) -> bool:
    """True for a Python or numpy integer (not a bool)."""
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


def is_real(v: object) -> bool:
    """True for a Python or numpy integer or float (not a bool); NaN and inf included."""
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def is_finite_real(v: object) -> bool:
    """True for a finite real number: :func:`is_real` and neither NaN nor infinite."""
    return is_real(v) and math.isfinite(v)  # type: ignore[arg-type]


class Constraint:
    """What one parameter accepts: :meth:`holds` tests a value, :attr:`expected` says it."""

    expected: str

    def test(self, value: Any) -> bool:
        raise NotImplementedError

    def holds(self, value: Any) -> bool:
        """Whether ``value`` is accepted (a value the test cannot even compare is not)."""
        try:
            return bool(self.test(value))
        except (TypeError, ValueError):
            return False

    def __str__(self) -> str:
        return self.expected


@dataclass(frozen=True)
class Predicate(Constraint):
    """A test written in place and the words that say what it accepts."""

    func: Callable[[Any], bool]
    expected: str

    def test(self, value: Any) -> bool:
        return bool(self.func(value))


def _bound(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class Interval(Constraint):
    """An integer (``kind`` int) or a finite real number (``kind`` float) in an interval.

    ``low`` or ``high`` None leaves that side open-ended; ``closed`` says which ends
    belong to it. The words follow the package's usage: "a positive integer", "an
    integer 1..50", "an integer >= 2", "a number >= 0", "a positive number", "a
    fraction in (0, 1]", "a number in [-1, 1]".
    """

    kind: type
    low: float | None
    high: float | None
    closed: Closed = "both"

    def test(self, value: Any) -> bool:
        if not (is_int(value) if self.kind is int else is_finite_real(value)):
            return False
        left = self.closed in ("both", "left")
        right = self.closed in ("both", "right")
        if self.low is not None and not (value >= self.low if left else value > self.low):
            return False
        return self.high is None or (value <= self.high if right else value < self.high)

    @property
    def expected(self) -> str:  # type: ignore[override]
        lo, hi = self.low, self.high
        left = self.closed in ("both", "left")
        right = self.closed in ("both", "right")
        if self.kind is int:
            if hi is None:
                start = int(lo) if lo is not None and left else None
                if start == 1 or (lo == 0 and not left):
                    return "a positive integer"
                return "an integer" if lo is None else f"an integer >= {start}"
            if lo is not None and left and right:
                return f"an integer {int(lo)}..{int(hi)}"
        if hi is None and lo is not None:
            if lo == 0 and not left:
                return "a positive number"
            return f"a number {'>=' if left else '>'} {_bound(lo)}"
        if lo is None and hi is not None:
            return f"a number {'<=' if right else '<'} {_bound(hi)}"
        if lo is None:
            return "a finite number"
        brackets = ("[" if left else "(", "]" if right else ")")
        what = "a fraction" if (lo, hi) == (0, 1) else "a number"
        assert hi is not None
        return f"{what} in {brackets[0]}{_bound(lo)}, {_bound(hi)}{brackets[1]}"


def _same(value: Any, option: Any) -> bool:
    """``value`` is ``option``: equal and of its type (True is not the option 1)."""
    if isinstance(value, bool) != isinstance(option, bool):
        return False
    return isinstance(value, type(option)) and bool(value == option)


@dataclass(frozen=True)
class Options(Constraint):
    """One of a few values: "'auto'", "'hold' or 'linear'", "one of 'a', 'b', 'c'"."""

    values: tuple[Any, ...]

    def test(self, value: Any) -> bool:
        return any(_same(value, v) for v in self.values)

    @property
    def expected(self) -> str:  # type: ignore[override]
        shown = [repr(v) for v in self.values]
        if len(shown) <= 2:
            return " or ".join(shown)
        return "one of " + ", ".join(shown)


@dataclass(frozen=True)
class AnyOf(Constraint):
    """Any of several constraints: "'auto' or an integer 1..50"."""

    constraints: tuple[Constraint, ...]

    def test(self, value: Any) -> bool:
        return any(c.holds(value) for c in self.constraints)

    @property
    def expected(self) -> str:  # type: ignore[override]
        return " or ".join(c.expected for c in self.constraints)


@dataclass(frozen=True)
class SequenceOf(Constraint):
    """A non-empty sequence whose every item meets ``item`` (an integer :class:`Interval`:
    "a non-empty sequence of integers 0..200")."""

    item: Constraint

    def test(self, value: Any) -> bool:
        items = list(value)
        return bool(items) and all(self.item.holds(x) for x in items)

    @property
    def expected(self) -> str:  # type: ignore[override]
        words = self.item.expected
        for one, many in (("an integer", "integers"), ("a number", "numbers")):
            if words.startswith(one):
                return f"a non-empty sequence of {many}{words[len(one) :]}"
        return f"a non-empty sequence, each {words}"


def require(
    ok: bool,
    name: str,
    expected: str,
    given: Any,
    *,
    owner: str | None = None,
    shown: str | None = None,
) -> None:
    """Raise :class:`~valvewatch.ParameterError` for ``name`` unless ``ok``: a test
    written in place, with the words of what it accepts (``shown``: how to show a large
    ``given``, e.g. an array's shape)."""
    if not ok:
        raise ParameterError(
            parameter=name, expected=expected, given=given, owner=owner, shown=shown
        )


#: A finite real number (neither NaN nor infinite), of any size.
FINITE = Interval(float, None, None)


def check(owner: str | None, name: str, value: Any, constraint: Constraint) -> None:
    """Raise :class:`~valvewatch.ParameterError` unless ``value`` meets ``constraint``."""
    if not constraint.holds(value):
        raise ParameterError(parameter=name, expected=constraint.expected, given=value, owner=owner)


def check_params(
    owner: str, params: Mapping[str, Any], constraints: Mapping[str, Constraint]
) -> None:
    """Check every parameter of ``owner`` against its declared constraint, in order.

    Every parameter in ``params`` must have an entry in ``constraints`` (so a new
    parameter cannot go unchecked by accident).
    """
    for name, value in params.items():
        if name not in constraints:
            raise TypeError(f"{owner} declares no constraint for its parameter {name!r}")
        check(owner, name, value, constraints[name])
