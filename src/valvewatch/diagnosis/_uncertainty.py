"""Uncertainty of a least-squares fit of the valve model: the effective sample size of an
autocorrelated residual, and standard errors that do not hide an undetermined parameter."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["UNIDENTIFIED_SE", "effective_samples", "standard_errors"]

Array = NDArray[np.float64]
#: Standard error (in the fitted scale) of a parameter the record does not determine.
UNIDENTIFIED_SE = 1e6


def effective_samples(r: Array) -> float:
    """Effective sample size ``n (1 - rho) / (1 + rho)`` of a residual (AR(1), rho >= 0)."""
    r = np.asarray(r, dtype=np.float64)
    n = r.size
    rc = r - r.mean()
    den = float(rc @ rc)
    rho = float(rc[1:] @ rc[:-1]) / den if den > 0 and n > 1 else 0.0
    rho = min(max(rho, 0.0), 0.99)
    return max(n * (1.0 - rho) / (1.0 + rho), 1.0)


def standard_errors(jac: Array, scale: float) -> Array:
    """``sqrt(diag(scale (J^T J)^-1))``; ``UNIDENTIFIED_SE`` for a parameter the record
    does not determine (one with weight on a null direction of ``J^T J``: the stroke
    time of a stem that never reaches its velocity limit)."""
    w, v = np.linalg.eigh(jac.T @ jac)
    null = w <= max(float(w.max()), 0.0) * 1e-12
    keep = ~null
    inv = (v[:, keep] / w[keep]) @ v[:, keep].T
    se = np.sqrt(np.maximum(np.diag(scale * inv), 0.0))
    free = np.any(np.abs(v[:, null]) > 1e-3, axis=1) if null.any() else np.zeros(se.size, bool)
    return np.where(np.isfinite(se) & ~free, se, UNIDENTIFIED_SE)
