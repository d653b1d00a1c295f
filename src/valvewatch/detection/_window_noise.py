"""Per-window thresholds and detection power from a model of the healthy residual.

The residual of a window of ``m`` usable samples is ``r = e + d``: ``e`` a stationary
Gaussian process with the healthy residual's variance (its upper confidence bound) and
autocorrelation (:class:`~valvewatch.detection.ResidualProcess`), and ``d`` what a healthy
valve may add within its declared tolerance (a friction that drifts by half a percent, the
identification's uncertainty), of which only a bound on the norm ``|d| <= b`` is known.

The window energy ``E = |e + d|^2`` is a quadratic form of a Gaussian vector. Its first
three cumulants are ``tr S + |d|^2``, ``2 tr S^2 + 4 d'Sd`` and ``8 tr S^3 + 24 d'S^2 d``
(``S`` the covariance over the window); it is approximated by the shifted gamma
distribution with these cumulants (Pearson type III, exact for white noise without ``d``;
see :func:`~valvewatch.detection.quadratic_form_quantile`). For the threshold the direction
of ``d`` is unknown: ``d'Sd <= lambda_max |d|^2`` is used, so the threshold holds for any
``d`` within the bound. For white noise this is the non-central chi-square quantile.

**Power.** A fault whose signature over the window is ``s`` (the healthy model's prediction
with the fault minus without it, from the input alone) raises the energy to ``|e + d + s|^2``;
with ``|d| <= b`` its distance from the origin is at least ``|s| - b``, so the power is at
least that of the signature shrunk to the norm ``|s| - b``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ._gamma import gamma_isf, gamma_sf
from ._residual_process import ResidualProcess

__all__ = ["WindowNoise"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class _Moments:
    tr1: float
    tr2: float
    tr3: float
    lam_max: float
    cov: Array


@dataclass(frozen=True)
class WindowNoise:
    """The healthy residual's noise model, for thresholds and power over windows.

    Parameters
    ----------
    variance : float
        Variance of the healthy residual (fraction of stroke squared); use an upper
        confidence bound (:meth:`from_residuals` does).
    acf : array_like
        Its autocorrelation at lags 0, 1, ... (``acf[0] = 1``); lags beyond are zero.
    """

    variance: float
    acf: tuple[float, ...] = (1.0,)
    _cache: dict[int, _Moments] = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        v = self.variance
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ParameterError(f"The 'variance' of WindowNoise must be positive. Got {v!r}.")
        acf = tuple(float(a) for a in np.asarray(self.acf, dtype=np.float64).ravel())
        if not acf or acf[0] != 1.0 or not all(math.isfinite(a) and abs(a) <= 1 for a in acf):
            raise ParameterError(
                "The 'acf' of WindowNoise must start at 1 and lie in -1..1. "
                f"Got {self.acf!r} instead."
            )
        object.__setattr__(self, "variance", float(v))
        object.__setattr__(self, "acf", acf)

    @classmethod
    def from_residuals(
        cls, residuals: list[Array], lags: int, *, confidence: float = 0.95, white: bool = False
    ) -> WindowNoise:
        """The noise of healthy residual segments: variance bound and autocorrelation.

        With ``white`` the autocorrelation is dropped (lag 0 only).
        """
        rp = ResidualProcess(residuals, lags, confidence)
        acf = (1.0,) if white else tuple(float(a) for a in rp.acf)
        return cls(rp.variance_ucb, acf)

    def _moments(self, m: int) -> _Moments:
        got = self._cache.get(m)
        if got is None:
            rho = np.zeros(m)
            k = min(m, len(self.acf))
            rho[:k] = self.acf[:k]
            lag = np.arange(m)
            cov = self.variance * rho[np.abs(lag[:, None] - lag)]  # scipy.linalg.toeplitz(rho)
            s2 = cov @ cov
            lam = float(np.linalg.eigvalsh(cov)[-1]) if k > 1 else self.variance
            got = _Moments(float(np.trace(cov)), float(np.trace(s2)), float(np.sum(s2 * cov)),
                           lam, cov)  # fmt: skip
            self._cache[m] = got
        return got

    def _gamma(self, k1: Array, k2: Array, k3: Array) -> tuple[Array, Array, Array]:
        shape = 4.0 * k2**3 / k3**2
        scale = k3 / (2.0 * k2)
        return shape, scale, k1 - shape * scale

    def thresholds(self, m: ArrayLike, bias_norm: ArrayLike, false_alarm_rate: float) -> Array:
        """The ``1 - false_alarm_rate`` quantile of each window's healthy energy.

        Parameters
        ----------
        m : array_like of int
            Usable samples of each window.
        bias_norm : array_like
            Bound ``b`` on the norm of what the healthy valve may add in each window.
        false_alarm_rate : float
            In (0, 1).
        """
        ms = np.asarray(m, dtype=np.int64)
        b2 = np.asarray(bias_norm, dtype=np.float64) ** 2 * np.ones(ms.shape)
        out = np.full(ms.shape, np.nan)
        for mi in np.unique(ms[ms > 0]):
            sel = ms == mi
            mo = self._moments(int(mi))
            k1 = mo.tr1 + b2[sel]
            k2 = 2 * mo.tr2 + 4 * mo.lam_max * b2[sel]
            k3 = 8 * mo.tr3 + 24 * mo.lam_max**2 * b2[sel]
            shape, scale, shift = self._gamma(k1, k2, k3)
            out[sel] = shift + gamma_isf(shape, false_alarm_rate) * scale
        return out

    def power(self, threshold: float, signal: Array, bias_norm: float) -> float:
        """Lower bound on ``P(|e + d + s|^2 > threshold)`` for the signature ``s``, ``|d| <= b``."""
        s = np.asarray(signal, dtype=np.float64)
        norm = float(np.sqrt(s @ s))
        if s.size == 0 or not math.isfinite(threshold):
            return 0.0
        c = s * (max(norm - bias_norm, 0.0) / norm) if norm > 0 else s
        mo = self._moments(s.size)
        sc = mo.cov @ c
        k1 = mo.tr1 + float(c @ c)
        k2 = 2 * mo.tr2 + 4 * float(c @ sc)
        k3 = 8 * mo.tr3 + 24 * float(sc @ sc)
        shape, scale, shift = self._gamma(np.array(k1), np.array(k2), np.array(k3))
        x = (threshold - shift) / scale
        return float(gamma_sf(shape, x)[()]) if x > 0 else 1.0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict (the variance bound and the autocorrelation)."""
        return {"variance": self.variance, "acf": list(self.acf)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> WindowNoise:
        """Read :meth:`to_dict`'s dict back."""
        try:
            return cls(float(d["variance"]), tuple(d["acf"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError(
                f"A window noise model needs 'variance' and 'acf': {exc}"
            ) from None
