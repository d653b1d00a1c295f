"""Estimator parameters: read from the constructor signature, checked against one table.

scikit-learn's idea: an estimator's parameters are its ``__init__`` keyword
arguments (:func:`get_params` reads them from the signature, so no list of
names is kept by hand), and each estimator declares its checks once, in a
table of constraints (:mod:`valvewatch._validation`) that ``check_params`` applies.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._errors import ParameterError
from .._validation import (
    AnyOf,
    Constraint,
    Interval,
    Options,
    Predicate,
    SequenceOf,
    check_params,
    is_int,
)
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


def integer(low: int, high: int | None = None, *, or_word: str | None = None) -> Constraint:
    """An integer ``low..high`` (``high`` None: no upper bound), or the string ``or_word``."""
    c: Constraint = Interval(int, low, high)
    return c if or_word is None else AnyOf((Options((or_word,)), c))


def integer_sequence(low: int, high: int) -> Constraint:
    """A non-empty sequence of integers ``low..high``."""
    return SequenceOf(Interval(int, low, high))


def boolean() -> Constraint:
    """True or False."""
    return Predicate(lambda v: isinstance(v, bool | np.bool_), "True or False")


def anything(expected: str) -> Constraint:
    """No check here (the value is checked where it is used); ``expected`` documents it."""
    return Predicate(lambda v: True, expected)


def number(low: float = 0.0) -> Constraint:
    """A finite number ``>= low``."""
    return Interval(float, low, None)


def fraction(*, open_low: bool = False, open_high: bool = False) -> Constraint:
    """A fraction in ``[0, 1]``, with either end open on request."""
    closed = {(False, False): "both", (True, False): "right", (False, True): "left"}
    return Interval(float, 0, 1, closed.get((open_low, open_high), "neither"))  # type: ignore[arg-type]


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
            raise ParameterError(  # the sentence says what is wrong: the name, not a value
                f"{type(est).__name__} has no parameter {k!r}; its parameters are "
                f"{', '.join(names)}.",
                parameter="params",
                expected=f"names of its parameters ({', '.join(names)})",
                given=k,
                owner=type(est).__name__,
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
    "selection": Options(tuple(SELECTIONS)),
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
    "progress": Predicate(lambda v: v is None or callable(v), "None or a callable"),
}
