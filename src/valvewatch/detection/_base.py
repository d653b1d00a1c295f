"""What every decision rule offers: a score per window and a verdict."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import NotFittedError, ParameterError
from ._energies import WindowEnergies

__all__ = ["DecisionRule", "as_features"]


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

    A window is faulty when its score is above :attr:`threshold_`.
    """

    kind: ClassVar[str] = ""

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

    def _require_fitted(self, *names: str) -> None:
        for name in names:
            if getattr(self, name, None) is None:
                raise NotFittedError(
                    f"This {type(self).__name__} is not fitted yet; call 'fit' first."
                )
