"""What one stiction method says about one record: :class:`MethodResult`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["CANNOT_TELL", "NO_STICTION", "STICTION", "VERDICTS", "MethodResult"]

STICTION = "stiction"
NO_STICTION = "no stiction"
CANNOT_TELL = "cannot tell"
#: The verdicts a method (and the combined check) gives.
VERDICTS: tuple[str, ...] = (STICTION, NO_STICTION, CANNOT_TELL)


@dataclass(frozen=True)
class MethodResult:
    """One method's verdict on a record, with its statistic and why.

    Attributes
    ----------
    name : str
        The method (``"horch"``, ``"he_curve_fit"``, ...).
    verdict : str
        One of :data:`VERDICTS`, at the method's own published thresholds.
    statistic : float or None
        The number the verdict is read from (None when it could not be computed).
    reference : str
        Where the method is published.
    reason : str
        One line: what the statistic was measured on, or why there is none.
    details : mapping of str to float
        Further numbers of the method (thresholds, intermediate statistics).
    """

    name: str
    verdict: str
    statistic: float | None
    reference: str
    reason: str = ""
    details: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")

    def to_dict(self) -> dict[str, object]:
        """``{"name", "verdict", "statistic", "reason", "details"}`` (finite numbers or None)."""
        return {
            "name": self.name,
            "verdict": self.verdict,
            "statistic": _finite(self.statistic),
            "reason": self.reason,
            "details": {k: _finite(v) for k, v in self.details.items()},
        }


def _finite(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None
