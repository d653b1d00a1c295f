"""Reference fits and surrogate inputs: the model's error on inputs it has not seen.

A short healthy record does not show how the trained network errs on new input
sequences. :func:`fit_references` refits the same network structure from other random
starts and on parts of the data; on :func:`surrogate_input` sequences (new inputs with the
statistics of the recorded one) the references' disagreement with the model measures
that error (see :class:`~valvewatch.detection.ToleranceThreshold`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError

__all__ = ["fit_references", "surrogate_input"]


def _piecewise_constant(u: NDArray[np.float64]) -> bool:
    return u.size > 1 and float(np.mean(np.diff(u) != 0)) < 0.5


def surrogate_input(
    inputs: Sequence[ArrayLike], n_samples: int, rng: np.random.Generator | int | None = None
) -> NDArray[np.float64]:
    """A new input sequence with the statistics of recorded inputs.

    Parameters
    ----------
    inputs : sequence of array_like
        Recorded input of each segment (normalised 0..1).
    n_samples : int
        Length of the surrogate.
    rng : numpy.random.Generator, int or None
        Random source.

    Returns
    -------
    ndarray of shape (n_samples,)
        Piecewise-constant inputs (most samples equal to the previous one): runs of the
        recorded levels and hold times, each drawn independently from the record's
        (level, hold) pairs. Otherwise: amplitude-adjusted phase-randomised surrogates
        of each segment (same spectrum and same distribution of values), concatenated.
    """
    g = np.random.default_rng(rng)
    segs = [np.asarray(x, dtype=np.float64).ravel() for x in inputs]
    segs = [s for s in segs if s.size >= 2]
    if not segs:
        raise ParameterError("surrogate inputs need a recorded input of at least 2 samples")
    allu = np.concatenate(segs)
    if _piecewise_constant(allu):
        levels, holds = [], []
        for s in segs:
            ch = np.flatnonzero(np.diff(s) != 0) + 1
            st, en = np.r_[0, ch], np.r_[ch, s.size]
            levels.append(s[st])
            holds.append(en - st)
        lv, hd = np.concatenate(levels), np.concatenate(holds)
        k = int(2 * n_samples / hd.mean()) + 10
        i = g.integers(0, lv.size, k)
        j = g.integers(0, hd.size, k)
        out = np.repeat(lv[i], hd[j])
        while out.size < n_samples:  # pragma: no cover - k is ample
            out = np.r_[out, out]
        return np.ascontiguousarray(out[:n_samples])
    parts: list[NDArray[np.float64]] = []
    total = 0
    while total < n_samples:
        s = segs[int(g.integers(0, len(segs)))]
        spec = np.fft.rfft(s - s.mean())
        phases = np.exp(2j * np.pi * g.random(spec.size))
        phases[0] = 1.0
        x = np.fft.irfft(np.abs(spec) * phases, n=s.size)
        sorted_vals = np.sort(s)
        x = sorted_vals[np.argsort(np.argsort(x))]  # same values as the record
        parts.append(x)
        total += x.size
    return np.ascontiguousarray(np.concatenate(parts)[:n_samples])


def _drop_block(segs: Sequence[NDArray[np.float64]], lo: int, hi: int) -> list[NDArray[np.float64]]:
    """The segments with the samples ``lo:hi`` of their concatenation removed."""
    out, start = [], 0
    for s in segs:
        a, b = start, start + s.size
        if lo > a:
            out.append(s[: min(lo, b) - a])
        if hi < b:
            out.append(s[max(hi, a) - a :])
        start = b
    return [x for x in out if x.size > 0]


def fit_references(
    model: Any,
    u_train: Sequence[ArrayLike],
    y_train: Sequence[ArrayLike],
    u_val: Sequence[ArrayLike] | None = None,
    y_val: Sequence[ArrayLike] | None = None,
    *,
    n_references: int = 4,
    n_folds: int = 4,
    min_samples: int = 10,
    rng: int = 0,
) -> list[Any]:
    """Refit ``model``'s structure from other random starts and on parts of its data.

    The reference fits are built like ``model`` (every constructor parameter copied),
    with its chosen orders and number of sigmoid units (a model fitted with ``"auto"``
    orders or size is refitted at what it chose, never searched again: the references
    are the same structure), no analysis step and seeds ``rng + 1000 + j``, and
    validated on the same validation segments:

    * ``n_references`` on the same training segments (they differ from the model where
      the data leave the network free);
    * ``n_folds`` each on the training samples less one of ``n_folds`` contiguous
      blocks (they also see where the model's fit rests on a few samples).

    Returns
    -------
    list
        ``n_references + n_folds`` fitted predictors.
    """
    cls = type(model)
    params = dict(model.get_params())
    if "n_sigmoids" in params and hasattr(model, "n_sigmoids_"):
        params["n_sigmoids"] = int(model.n_sigmoids_)
    orders = getattr(model, "orders_", None)
    for name in ("na", "nb", "nk", "n_du"):
        if name in params and orders is not None and hasattr(orders, name):
            params[name] = int(getattr(orders, name))
    if "analysis" in params:
        params["analysis"] = False
    ut = [np.asarray(x, dtype=np.float64).ravel() for x in u_train]
    yt = [np.asarray(x, dtype=np.float64).ravel() for x in y_train]
    sets: list[tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]] = [
        (ut, yt)
    ] * n_references
    total = sum(x.size for x in ut)
    edges = np.linspace(0, total, n_folds + 1).astype(int) if n_folds > 1 else np.zeros(1, int)
    for k in range(edges.size - 1):
        us = _drop_block(ut, edges[k], edges[k + 1])
        ys = _drop_block(yt, edges[k], edges[k + 1])
        keep = [i for i, x in enumerate(us) if x.size >= min_samples]
        if keep:
            sets.append(([us[i] for i in keep], [ys[i] for i in keep]))
    refs = []
    for j, (us_, ys_) in enumerate(sets):
        params["rng"] = int(rng) + 1000 + j
        refs.append(cls(**params).fit(us_, ys_, u_val, y_val))
    return refs
