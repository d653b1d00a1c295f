"""Choudhury's higher-order statistics test: is the loop's error non-Gaussian and nonlinear?

Choudhury, Shah and Thornhill, "Diagnosis of poor control-loop performance using
higher-order statistics", Automatica 40 (2004) 1719-1728. A linear loop driven by
Gaussian noise has a flat squared bicoherence; a valve's stiction is a nonlinearity that
couples frequencies and raises it. From the squared bicoherence ``bic2(f1, f2)`` over
the principal domain (segments of 64 samples, half overlapping, Hann window), with ``K``
segments:

* the non-Gaussianity index ``NGI = mean(significant bic2) - chi2_0.05(2) / (2 K)``
  (significant: above ``chi2_0.05(2) / (2 K)``, the 5 % level of a Gaussian signal);
* the nonlinearity index ``NLI = |max bic2 - (mean + 2 std of the robust bic2)|`` (robust:
  without the lowest and highest 10 %).

``NGI > 0.001`` and ``NLI > 0.01`` is a nonlinear loop (stiction, the most common
nonlinearity of a loop); ``NGI <= 0.001`` (Gaussian) or ``NLI <= 0.01`` a linear one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._prepare import LoopSignals
from ._result import CANNOT_TELL, NO_STICTION, STICTION, MethodResult
from ._signals import detrend

__all__ = ["CHOUDHURY_REFERENCE", "bicoherence", "bicoherence_test", "nonlinearity_indices"]

CHOUDHURY_REFERENCE = "Choudhury, Shah, Thornhill, Automatica 40 (2004) 1719-1728"
SEGMENT = 64
NGI_LIMIT, NLI_LIMIT = 0.001, 0.01
_CHI2_05_2 = 5.991464547107979  # the 95 % quantile of chi-square with 2 degrees of freedom


def bicoherence(x: NDArray[np.float64], segment: int = SEGMENT) -> tuple[NDArray[np.float64], int]:
    """Squared bicoherence over the principal domain (``0 < f2 <= f1``, ``f1 + f2 < 1/2``)
    of ``x``, as a flat array, and the number of segments averaged."""
    x = detrend(np.asarray(x, dtype=np.float64))
    step = segment // 2
    starts = range(0, x.size - segment + 1, step)
    w = np.hanning(segment)
    segs = np.array([detrend(x[a : a + segment]) * w for a in starts])
    k = segs.shape[0]
    f = np.fft.fft(segs, axis=1)
    m = segment // 2
    i1, i2 = np.meshgrid(np.arange(1, m), np.arange(1, m), indexing="ij")
    keep = (i2 <= i1) & (i1 + i2 < m)
    i1, i2 = i1[keep], i2[keep]
    x1, x2, x12 = f[:, i1], f[:, i2], f[:, i1 + i2]
    num = np.abs(np.mean(x1 * x2 * np.conj(x12), axis=0)) ** 2
    den = np.mean(np.abs(x1 * x2) ** 2, axis=0) * np.mean(np.abs(x12) ** 2, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        bic2 = np.where(den > 0, num / den, 0.0)
    return np.asarray(bic2, dtype=np.float64), int(k)


def nonlinearity_indices(x: NDArray[np.float64]) -> tuple[float, float, int]:
    """``(NGI, NLI, K)`` of a signal."""
    bic2, k = bicoherence(x)
    crit = _CHI2_05_2 / (2.0 * k)
    sig = bic2[bic2 > crit]
    ngi = float(np.mean(sig) - crit) if sig.size else -crit
    lo, hi = np.quantile(bic2, [0.1, 0.9])
    robust = bic2[(bic2 >= lo) & (bic2 <= hi)]
    nli = float(abs(np.max(bic2) - (np.mean(robust) + 2.0 * np.std(robust))))
    return ngi, nli, k


def bicoherence_test(s: LoopSignals) -> MethodResult:
    """Choudhury's NGI/NLI test on the loop's error (SP - PV, or the PV)."""
    if s.n < 4 * SEGMENT or not np.any(s.error != s.error[0]):
        return MethodResult("bicoherence", CANNOT_TELL, None, CHOUDHURY_REFERENCE,
                            f"fewer than {4 * SEGMENT} samples, or a constant error")  # fmt: skip
    ngi, nli, k = nonlinearity_indices(s.error)
    nonlinear = ngi > NGI_LIMIT and nli > NLI_LIMIT
    how = (
        "non-Gaussian and nonlinear"
        if nonlinear
        else ("Gaussian" if ngi <= NGI_LIMIT else "non-Gaussian but linear")
    )
    return MethodResult(
        "bicoherence", STICTION if nonlinear else NO_STICTION, nli, CHOUDHURY_REFERENCE,
        f"the {s.oscillation.signal} is {how} (NGI {ngi:.4f}, NLI {nli:.3f}, {k} segments)",
        {"ngi": ngi, "nli": nli, "segments": float(k), "ngi_limit": NGI_LIMIT,
         "nli_limit": NLI_LIMIT},
    )  # fmt: skip
