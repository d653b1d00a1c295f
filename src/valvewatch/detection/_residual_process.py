"""The healthy residual as a stationary Gaussian process, and quantiles of window energies.

Used by :class:`~valvewatch.detection.ToleranceThreshold`: the residual of a window is a
Gaussian vector with the held-out residual's mean, variance (replaced by an upper
confidence bound) and autocorrelation, and its energy a quadratic form of it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._errors import ParameterError

__all__ = ["ResidualProcess", "quadratic_form_quantile"]


class ResidualProcess:
    """Mean, variance and autocorrelation of a residual, with an upper bound on the variance.

    Parameters
    ----------
    residuals : sequence of array_like
        Residual of each contiguous segment (fraction of stroke).
    lags : int
        Autocorrelation lags 0..lags-1 are estimated (the window length).
    confidence : float
        Confidence of the upper bound on the variance.

    Attributes
    ----------
    mean, variance : float
        Sample mean and variance (pooled over the segments).
    acf : ndarray of shape (lags,)
        Autocorrelation (biased estimator, positive semi-definite), ``acf[0] = 1``.
    n, n_eff : int, float
        Samples, and effective independent samples ``n / (1 + 2 sum rho(h)^2)``.
    variance_ucb : float
        Upper confidence bound on the variance.
    """

    def __init__(self, residuals: Sequence[ArrayLike], lags: int, confidence: float = 0.95) -> None:
        segs = [np.asarray(r, dtype=np.float64).ravel() for r in residuals]
        segs = [s for s in segs if s.size >= 2]
        n = sum(s.size for s in segs)
        if n < 2 * lags:
            raise ParameterError(
                f"modelling the healthy residual over {lags}-sample windows needs at least "
                f"{2 * lags} held-out samples; got {n}"
            )
        if not all(np.all(np.isfinite(s)) for s in segs):
            raise ParameterError("The held-out residual contains NaN or infinite values.")
        mean = float(sum(s.sum() for s in segs) / n)
        var = float(sum(((s - mean) ** 2).sum() for s in segs) / n)
        acov = np.zeros(lags)
        for s in segs:
            c = s - mean
            m = min(lags, c.size)
            acov[:m] += [float(c[: c.size - h] @ c[h:]) for h in range(m)]
        acov /= n
        acf = acov / acov[0] if acov[0] > 0 else np.r_[1.0, np.zeros(lags - 1)]
        self.mean = mean
        self.variance = var
        self.acf = acf
        self.n = n
        self.n_eff = float(n / (1.0 + 2.0 * float(np.sum(acf[1:] ** 2))))
        self.confidence = float(confidence)
        from scipy import special  # the chi-square quantile, as scipy.stats computes it

        q = 2.0 * special.gammaincinv(self.n_eff / 2.0, 1.0 - confidence)
        self.variance_ucb = float(var * self.n_eff / q)


def quadratic_form_quantile(
    prob: float,
    covariance: ArrayLike,
    means: ArrayLike | None = None,
) -> float:
    """Quantile of ``|d + e|^2``, ``e ~ N(0, covariance)``, ``d`` drawn from given windows.

    Parameters
    ----------
    prob : float
        Probability level, e.g. 0.99.
    covariance : array_like of shape (n, n)
        Covariance ``S`` of the Gaussian part over one window.
    means : array_like of shape (n_windows, n), optional
        The deterministic part ``d`` of each window, equally likely (default: zero).

    Returns
    -------
    float
        ``t`` with ``mean_w P(|d_w + e|^2 <= t) = prob``.

    Notes
    -----
    Each window's ``|d + e|^2`` has the cumulants ``k1 = tr S + |d|^2``,
    ``k2 = 2 tr S^2 + 4 d'Sd`` and ``k3 = 8 tr S^3 + 24 d'S^2 d``; its distribution is
    approximated by the shifted gamma distribution with these three cumulants (Pearson
    type III): shape ``4 k2^3 / k3^2``, scale ``k3 / (2 k2)``, shift
    ``k1 - 2 k2^2 / k3``. It is exact for ``S = s2 I`` and ``d = 0`` (``s2 chi^2_n``) and
    within about 1 % of the 0.99 quantile for AR(1) residuals up to a lag-1 correlation
    of 0.97 (the two-moment Satterthwaite approximation is 7 % low there).

    Examples
    --------
    >>> from scipy import stats
    >>> q = quadratic_form_quantile(0.99, 2.0 * np.eye(160))
    >>> bool(np.isclose(q, 2.0 * stats.chi2.ppf(0.99, 160)))
    True
    """
    from scipy import optimize, stats

    s = np.asarray(covariance, dtype=np.float64)
    n = s.shape[0]
    d = np.zeros((1, n)) if means is None else np.asarray(means, dtype=np.float64)
    s2 = s @ s
    tr1, tr2, tr3 = float(np.trace(s)), float(np.trace(s2)), float(np.sum(s2 * s))
    sd = d @ s
    k1 = tr1 + np.einsum("wi,wi->w", d, d)
    k2 = 2.0 * tr2 + 4.0 * np.einsum("wi,wi->w", d, sd)
    k3 = 8.0 * tr3 + 24.0 * np.einsum("wi,wi->w", sd, sd)
    if not np.all(k2 > 0):
        raise ParameterError("The covariance of the residual must not be zero.")
    shape, scale = 4.0 * k2**3 / k3**2, k3 / (2.0 * k2)
    shift = k1 - shape * scale

    def excess(t: float) -> float:
        return float(np.mean(stats.gamma.cdf(t - shift, shape, scale=scale))) - prob

    each = shift + stats.gamma.ppf(prob, shape, scale=scale)
    lo, hi = float(np.min(each)), float(np.max(each))
    if hi - lo <= 1e-12 * abs(hi):
        return hi
    return float(optimize.brentq(excess, lo, hi, xtol=1e-14 * abs(hi), rtol=1e-12))
