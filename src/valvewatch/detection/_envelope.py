"""The operating envelope a model was trained on, and the windows that leave it.

A model of the healthy valve is trusted where its training record went: over the input
levels and stem positions it saw. :class:`OperatingEnvelope` keeps, for the input and for
the position, the band between a low and a high quantile of the training record (0.5 % and
99.5 % by default) widened by a margin, and the share of training samples in each tenth of
the range (for reports). A window is outside the envelope when more than
``max_outside`` of its samples lie outside either band; such a window's verdict is "outside
the trained envelope", never faulty.

The margin depends on the model: a data-driven predictor extrapolates badly (a small margin:
5 % of the span, the default), the physical valve model holds wherever the valve is the same
valve (a wide margin, up to the whole range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError

__all__ = ["OperatingEnvelope"]

Array = NDArray[np.float64]


def _band(x: Array, q: float, margin: float) -> tuple[float, float]:
    lo, hi = np.quantile(x, [q, 1.0 - q])
    return float(lo - margin), float(hi + margin)


@dataclass(frozen=True)
class OperatingEnvelope:
    """The input and position bands of a training record (see the module notes).

    Attributes
    ----------
    input_band, position_band : (float, float)
        Normalised input and position (fractions 0..1) the model is trusted between.
    max_outside : float
        A window with more than this share of samples outside a band is outside.
    input_histogram, position_histogram : tuple of float
        Share of the training samples in each tenth of 0..1 (for reports).
    """

    input_band: tuple[float, float]
    position_band: tuple[float, float]
    max_outside: float = 0.2
    input_histogram: tuple[float, ...] = ()
    position_histogram: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for name in ("input_band", "position_band"):
            v = getattr(self, name)
            try:
                lo, hi = (float(x) for x in v)
            except (TypeError, ValueError):
                lo = hi = math.nan
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ParameterError(
                    f"The '{name}' of OperatingEnvelope must be (low, high) with low <= high. "
                    f"Got {v!r} instead."
                )
            object.__setattr__(self, name, (lo, hi))
        f = self.max_outside
        if not (isinstance(f, int | float) and 0 <= f < 1):
            raise ParameterError(
                f"The 'max_outside' of OperatingEnvelope must be in [0, 1). Got {f!r}."
            )

    @classmethod
    def from_training(
        cls, u: ArrayLike, y: ArrayLike, *, quantile: float = 0.005, margin: float = 0.05,
        max_outside: float = 0.2,
    ) -> OperatingEnvelope:  # fmt: skip
        """The envelope of a training record (normalised input and position)."""
        ua = np.asarray(u, dtype=np.float64).ravel()
        ya = np.asarray(y, dtype=np.float64).ravel()
        if ua.size == 0 or ua.shape != ya.shape:
            raise ParameterError("The 'u' and 'y' arguments must be non-empty and of one length.")
        if not (0 <= quantile < 0.5 and margin >= 0):
            raise ParameterError(
                f"The 'quantile' must be in [0, 0.5) and the 'margin' >= 0. Got {quantile!r}, "
                f"{margin!r}."
            )
        edges = np.linspace(0.0, 1.0, 11)

        def hist(x: Array) -> tuple[float, ...]:
            h, _ = np.histogram(np.clip(x, 0.0, 1.0), bins=edges)
            return tuple(float(v) for v in h / x.size)

        return cls(_band(ua, quantile, margin), _band(ya, quantile, margin), max_outside,
                   hist(ua), hist(ya))  # fmt: skip

    def outside_share(self, u: ArrayLike, y: ArrayLike) -> float:
        """Share of the samples of a stretch outside the input or the position band."""
        ua = np.asarray(u, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        if ua.size == 0:
            return 0.0
        (ul, uh), (yl, yh) = self.input_band, self.position_band
        out = (ua < ul) | (ua > uh) | (ya < yl) | (ya > yh)
        return float(out.mean())

    def outside(self, u: ArrayLike, y: ArrayLike, bounds: ArrayLike) -> NDArray[np.bool_]:
        """Whether each window ``(start, end)`` of the record lies outside the envelope."""
        ua = np.asarray(u, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        b = np.asarray(bounds, dtype=np.int64).reshape(-1, 2)
        return np.array(
            [self.outside_share(ua[s:e], ya[s:e]) > self.max_outside for s, e in b], dtype=bool
        )

    def describe(self) -> str:
        """One line: the two bands in %."""
        (ul, uh), (yl, yh) = self.input_band, self.position_band
        return (f"input {100 * ul:.0f}..{100 * uh:.0f} %, position {100 * yl:.0f}..{100 * yh:.0f} "
                "% of stroke")  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict; :meth:`from_dict` reads it back."""
        return {
            "kind": "operating_envelope",
            "version": 1,
            "input_band": list(self.input_band),
            "position_band": list(self.position_band),
            "max_outside": self.max_outside,
            "input_histogram": list(self.input_histogram),
            "position_histogram": list(self.position_histogram),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> OperatingEnvelope:
        """Read :meth:`to_dict`'s dict, checking kind and version."""
        if not isinstance(d, dict) or d.get("kind") != "operating_envelope":
            raise ModelFileError("An operating envelope must have kind 'operating_envelope'.")
        if d.get("version") != 1:
            raise ModelFileError(
                f"Operating envelope version {d.get('version')!r} is not supported."
            )
        try:
            return cls(tuple(d["input_band"]), tuple(d["position_band"]), float(d["max_outside"]),
                       tuple(d["input_histogram"]), tuple(d["position_histogram"]))  # fmt: skip
        except (KeyError, TypeError, ValueError, ParameterError) as exc:
            raise ModelFileError(f"The operating envelope is invalid: {exc}") from None
