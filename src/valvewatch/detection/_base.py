"""What every decision rule offers: a score per window and a verdict; the table of rules.

Every concrete rule is a subclass of :class:`DecisionRule` with a ``kind``; defining the
class registers it under that name, in one table from which :func:`rule_from_dict`, the
detector and the command line's ``--rule`` choices are derived. Adding a rule is one new
module in this package with one class (and its tests): the table imports every module of
the package before it answers, so nothing else needs editing.

Verdicts come from the rule only: :meth:`DecisionRule.predict` (by default
``score > threshold_``), which batch and streaming detection and the experiments all call.
"""

from __future__ import annotations

import importlib
import pkgutil
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, NotFittedError, ParameterError
from ._energies import WindowEnergies
from ._predictor import Predictor, predictor_signature, same_predictor

__all__ = [
    "DecisionRule",
    "as_features",
    "check_rule_fits",
    "rule_class",
    "rule_from_dict",
    "rule_kinds",
]

_RULES: dict[str, type[DecisionRule]] = {}


def as_features(energies: WindowEnergies | ArrayLike) -> WindowEnergies:
    """Accept :class:`WindowEnergies` or an array of shape (n_windows, 3) of ``E_u, E_y, E_r``.

    An array carries no centred energies; they are set to NaN, and a statistic that needs
    them refuses it.
    """
    if isinstance(energies, WindowEnergies):
        return energies
    x = np.asarray(energies, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ParameterError(
            "Energies must be WindowEnergies or an array of shape (n_windows, 3) with columns "
            f"E_u, E_y, E_r. Got shape {x.shape}."
        )
    if not np.all(np.isfinite(x)) or np.any(x < 0):
        raise ParameterError("Energies must be finite and non-negative.")
    n = x.shape[0]
    nan = np.full(n, np.nan)
    i = np.zeros(n, dtype=np.int64)
    return WindowEnergies(i, i, x[:, 0], x[:, 1], x[:, 2], nan, nan.copy())


def check_labels(labels: ArrayLike, n: int, owner: str) -> NDArray[np.bool_]:
    """Labels as booleans (True = faulty), one per window, both classes present."""
    lab = np.asarray(labels)
    if lab.shape != (n,):
        raise ParameterError(
            f"The 'labels' argument of {owner} must have one entry per window ({n}). "
            f"Got shape {lab.shape}."
        )
    if lab.dtype != np.bool_:
        if not np.all(np.isin(lab, (0, 1))):
            raise ParameterError(
                f"The 'labels' argument of {owner} must be booleans or 0/1 (1 = faulty)."
            )
        lab = lab.astype(bool)
    if lab.all() or not lab.any():
        raise ParameterError(
            f"{owner} needs both healthy and faulty windows to learn from; got only "
            f"{'faulty' if lab.all() else 'healthy'} ones."
        )
    return lab


class DecisionRule(ABC):
    """A rule that turns window energies into a score and a faulty/normal verdict.

    A window is faulty when :meth:`predict` says so; by default, when its score is
    above :attr:`threshold_`. A subclass may override :meth:`predict` (for example to
    flag a score outside a band); detection and the experiments honour it.

    A subclass with a non-empty ``kind`` is registered under it (see the module docs);
    ``class MyRule(DecisionRule, register=False)`` keeps a rule out of the table.

    Attributes
    ----------
    window_ : int or None
        Samples per window of the record the rule was calibrated on, when it was
        (:meth:`remember_calibration`); detection with another window is refused.
    predictor_signature_ : tuple of float or None
        :func:`~valvewatch.detection.predictor_signature` of the predictor it was
        calibrated with; detection with another predictor is refused.
    """

    kind: ClassVar[str] = ""
    #: Whether :meth:`from_threshold` makes this rule from a threshold alone.
    from_threshold_alone: ClassVar[bool] = False
    window_: int | None = None
    predictor_signature_: tuple[float, ...] | None = None

    def __init_subclass__(cls, register: bool = True, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        kind = cls.__dict__.get("kind", "")
        if not register or not kind:
            return
        old = _RULES.get(kind)
        same = old is not None and (old.__module__, old.__qualname__) == (
            cls.__module__,
            cls.__qualname__,
        )
        if old is not None and not same:
            raise TypeError(
                f"decision rule kind {kind!r} of {cls.__qualname__} is already taken by "
                f"{old.__module__}.{old.__qualname__}"
            )
        _RULES[kind] = cls

    @property
    @abstractmethod
    def threshold_(self) -> float:
        """The score above which a window is faulty."""

    @abstractmethod
    def score(self, energies: WindowEnergies | ArrayLike) -> NDArray[np.float64]:
        """Score of each window (larger = more likely faulty)."""

    def predict(self, energies: WindowEnergies | ArrayLike) -> NDArray[np.bool_]:
        """Verdict of each window: True = faulty."""
        return self.score(energies) > self.threshold_

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description from which :func:`rule_from_dict` rebuilds the rule."""

    @classmethod
    @abstractmethod
    def from_dict(cls, d: dict[str, Any]) -> DecisionRule:
        """Rebuild a fitted rule from :meth:`to_dict`."""

    @classmethod
    def from_threshold(cls, threshold: float) -> DecisionRule:
        """The rule with a given threshold on its score, for a rule that needs nothing else.

        Only rules with ``from_threshold_alone = True`` (:class:`CommonThreshold`) can be
        made so; the others need fitting (a classifier) or calibration (the one-class
        rule) and raise :class:`ParameterError`.
        """
        raise ParameterError(
            f"A {cls.kind or cls.__name__} rule cannot be made from a 'threshold' alone; "
            "fit or calibrate it."
        )

    def remember_calibration(self, predictor: Predictor, window: int) -> None:
        """Record that this rule holds for ``predictor`` and windows of ``window`` samples."""
        self.window_ = int(window)
        self.predictor_signature_ = predictor_signature(predictor)

    def calibration_context(self) -> dict[str, Any]:
        """The remembered window and predictor signature as JSON-able entries (maybe none)."""
        out: dict[str, Any] = {}
        if self.window_ is not None:
            out["window"] = self.window_
        if self.predictor_signature_ is not None:
            out["predictor_signature"] = list(self.predictor_signature_)
        return out

    def _require_fitted(self, *names: str) -> None:
        for name in names:
            if getattr(self, name, None) is None:
                raise NotFittedError(
                    f"This {type(self).__name__} is not fitted yet; call 'fit' first."
                )


_discovered: list[bool] = []


def _discover() -> None:
    """Import every module of this package (once), so that every rule in one is registered."""
    if _discovered:
        return
    package = importlib.import_module(__package__ or "valvewatch.detection")
    for mod in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"{package.__name__}.{mod.name}")
    _discovered.append(True)


def rule_kinds() -> tuple[str, ...]:
    """The ``kind`` of every registered decision rule, in order of registration.

    Examples
    --------
    >>> {"classifier", "threshold", "one-class"} <= set(rule_kinds())
    True
    """
    _discover()
    return tuple(_RULES)


def rule_class(kind: str) -> type[DecisionRule]:
    """The rule class registered as ``kind``."""
    _discover()
    if kind not in _RULES:
        raise ParameterError(
            f"The 'kind' argument must be one of {', '.join(_RULES)}. Got {kind!r} instead."
        )
    return _RULES[kind]


def rule_from_dict(d: dict[str, Any]) -> DecisionRule:
    """Rebuild a fitted decision rule from its ``to_dict()`` description."""
    _discover()
    if not isinstance(d, dict) or d.get("rule") not in _RULES:
        got = d.get("rule") if isinstance(d, dict) else type(d).__name__
        raise ModelFileError(f"unknown decision rule {got!r}; expected one of {', '.join(_RULES)}")
    rule = _RULES[d["rule"]].from_dict(d)
    window, signature = d.get("window"), d.get("predictor_signature")
    try:
        if window is not None:
            rule.window_ = int(window)
        if signature is not None:
            rule.predictor_signature_ = tuple(float(v) for v in signature)
    except (TypeError, ValueError) as exc:
        raise ModelFileError(
            f"the {d['rule']} rule description has a bad window or predictor signature ({exc})"
        ) from exc
    return rule


def check_rule_fits(rule: DecisionRule, predictor: Predictor, window: int) -> None:
    """Refuse a rule calibrated on another window length or for another predictor.

    Raises
    ------
    ParameterError
        Naming the 'window' or the 'rule' argument.
    """
    calibrated_window = getattr(rule, "window_", None)
    if calibrated_window is not None and int(window) != calibrated_window:
        raise ParameterError(
            f"The 'window' argument is {window}, but the {rule.kind} rule was calibrated on "
            f"{calibrated_window}-sample windows and holds only for them; use "
            f"window={calibrated_window} "
            "or calibrate a rule for this window."
        )
    sig = getattr(rule, "predictor_signature_", None)
    if sig is not None and not same_predictor(predictor, sig):
        raise ParameterError(
            f"The 'rule' argument ({rule.kind}) was calibrated for another predictor (its "
            "free-run response to the probe input differs); calibrate a rule for this "
            "predictor (calibrate_one_class_rule)."
        )
