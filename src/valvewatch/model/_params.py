"""Estimator parameters: read from the constructor signature, checked against one table.

scikit-learn's idea: an estimator's parameters are its ``__init__`` keyword
arguments (:func:`get_params` reads them from the signature, so no list of
names is kept by hand), and each estimator declares its checks once, in a
table of :class:`Constraint` objects that :func:`check_params` applies.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import ParameterError
from ._selection import SELECTIONS

__all__ = [
    "NARX_CONSTRAINTS",
    "Constraint",
    "Parameters",
    "anything",
    "boolean",
    "check_params",
    "fraction",
    "get_params",
    "integer",
    "integer_sequence",
    "is_int",
    "number",
    "param_names",
    "set_params",
]


@dataclass(frozen=True)
class Constraint:
    """A test on one parameter value and the words that say what it accepts."""

    test: Callable[[Any], bool]
    expected: str

    def holds(self, value: Any) -> bool:
        try:
            return bool(self.test(value))
        except (TypeError, ValueError):
            return False


def is_int(v: object) -> bool:
    """True for a Python or numpy integer (not a bool)."""
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


def _is_number(v: object) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def integer(low: int, high: int | None = None, *, or_word: str | None = None) -> Constraint:
    """An integer ``low..high`` (``high`` None: no upper bound), or the string ``or_word``."""
    if high is None:
        words = "a positive integer" if low == 1 else f"an integer >= {low}"
    else:
        words = f"an integer {low}..{high}"

    def ok(v: Any) -> bool:
        if or_word is not None and isinstance(v, str):
            return v == or_word
        return is_int(v) and v >= low and (high is None or v <= high)

    return Constraint(ok, words if or_word is None else f"{or_word!r} or {words}")


def integer_sequence(low: int, high: int) -> Constraint:
    """A non-empty sequence of integers ``low..high``."""

    def ok(v: Any) -> bool:
        items = list(v)
        return bool(items) and all(is_int(x) and low <= x <= high for x in items)

    return Constraint(ok, f"a non-empty sequence of integers {low}..{high}")


def boolean() -> Constraint:
    """True or False."""
    return Constraint(lambda v: isinstance(v, bool | np.bool_), "True or False")


def anything(expected: str) -> Constraint:
    """No check here (the value is checked where it is used); ``expected`` documents it."""
    return Constraint(lambda v: True, expected)


def number(low: float = 0.0) -> Constraint:
    """A finite number ``>= low``."""
    return Constraint(
        lambda v: _is_number(v) and math.isfinite(v) and v >= low, f"a number >= {low:g}"
    )


def fraction(*, open_low: bool = False, open_high: bool = False) -> Constraint:
    """A fraction in ``[0, 1]``, with either end open on request."""
    lo, hi = ("(" if open_low else "["), (")" if open_high else "]")

    def ok(v: Any) -> bool:
        if not _is_number(v):
            return False
        above = v > 0 if open_low else v >= 0
        below = v < 1 if open_high else v <= 1
        return bool(above and below)

    return Constraint(ok, f"a fraction in {lo}0, 1{hi}")


def param_names(cls: type) -> list[str]:
    """Names of the keyword parameters of ``cls.__init__``, in signature order."""
    sig = inspect.signature(cls.__init__)  # type: ignore[misc]
    return [
        p.name
        for p in sig.parameters.values()
        if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]


def get_params(est: object) -> dict[str, Any]:
    """The estimator's parameters (constructor arguments) and their current values."""
    return {name: getattr(est, name) for name in param_names(type(est))}


def set_params(est: object, params: Mapping[str, Any]) -> None:
    """Set the estimator's parameters by name; refuse a name that is not one of them."""
    names = get_params(est)
    for k, v in params.items():
        if k not in names:
            raise ParameterError(
                f"{type(est).__name__} has no parameter {k!r}; its parameters are "
                f"{', '.join(names)}."
            )
        setattr(est, k, v)


class Parameters:
    """``get_params`` and ``set_params`` of an estimator whose parameters are its
    constructor's keyword arguments (the scikit-learn convention)."""

    def get_params(self) -> dict[str, Any]:
        """The constructor parameters and their values (read from the signature)."""
        return get_params(self)

    def set_params(self, **params: Any) -> Any:
        """Set constructor parameters by name; returns ``self``."""
        set_params(self, params)
        return self


def check_params(
    owner: str, params: Mapping[str, Any], constraints: Mapping[str, Constraint]
) -> None:
    """Raise :class:`ParameterError` for the first parameter that breaks its constraint.

    Every parameter in ``params`` must have an entry in ``constraints`` (so a
    new parameter cannot go unchecked by accident).
    """
    for name, value in params.items():
        if name not in constraints:
            raise TypeError(f"{owner} declares no constraint for its parameter {name!r}")
        c = constraints[name]
        if not c.holds(value):
            raise ParameterError(
                f"The '{name}' parameter of {owner} must be {c.expected}. Got {value!r} instead.",
                params=(name,),
            )


#: The check of every parameter of :class:`~valvewatch.model.NarxPredictor`, declared once.
NARX_CONSTRAINTS: dict[str, Constraint] = {
    "na": integer(1, 50, or_word="auto"),
    "nb": integer(1, 50, or_word="auto"),
    "n_sigmoids": integer(0, 200, or_word="auto"),
    "nk": integer(0, 50, or_word="auto"),
    "n_du": integer(0, 50, or_word="auto"),
    "extra_nb": integer(1, 50, or_word="same"),
    "sigmoid_grid": integer_sequence(0, 200),
    "n_starts": integer(1),
    "n_average": integer(1),
    "max_iter": integer(1),
    "sweep_iter": integer(1),
    "prefit_iter": integer(0),
    "selection": Constraint(lambda v: v in SELECTIONS, " or ".join(map(repr, SELECTIONS))),
    "selection_starts": integer(0),
    "selection_window": integer(2),
    "selection_quantile": fraction(open_low=True),
    "stall_tol": number(),
    "alpha": number(),
    "cv_tol": number(),
    "val_fraction": fraction(open_low=True, open_high=True),
    "max_fit_samples": integer(1000),
    "clip_margin": number(),
    "init_along": fraction(),
    "analysis": boolean(),
    "rng": anything("a numpy Generator, an integer or None"),  # checked by as_generator
    "progress": Constraint(lambda v: v is None or callable(v), "None or a callable"),
}
