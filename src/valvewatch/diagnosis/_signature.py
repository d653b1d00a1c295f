"""Isolation by signature: window features of a residual bank, a classifier, and groups.

Where a valve has several residuals (the DAMADICS bank: stem position X' and flow F'), the
*shape* of what each residual does over a window tells faults apart that a single energy
cannot: an open bypass raises the flow at every position and leaves X' alone, a clogged
stem shows in X' only near the top of its travel, a faster E/P stage only while the stem
moves. :func:`signature_features` turns the residuals of a window (and the input CV that
drove it) into numbers that describe that shape; :class:`SignatureClassifier` (linear
discriminant analysis with a shrunk pooled covariance, numpy only) learns them from
simulated faults; :func:`merge_groups` merges the classes that the classifier's
cross-validated confusion (:func:`cross_validated_confusion`) cannot tell apart into groups.

Features of one window of ``w`` samples, for each residual ``r`` (already divided by its
healthy rms, so 1 is the healthy level):

* ``energy``: ``log10(mean r^2)``, the residual's energy (the only feature that grows with
  the fault's size);
* ``sign``: ``mean r / rms r`` in -1..1, the residual's sign and how much of it is a level;
* ``corr_cv``: the correlation of ``r`` with CV (a residual that follows the input's level,
  e.g. a gain or an offset that grows with the opening);
* ``corr_dcv``: the correlation of ``r`` with CV's increments ``CV[k] - CV[k-1]`` (a rate:
  faster or slower strokes);
* ``asym``: ``(mean r over opening steps - mean r over closing steps) / rms r``, the
  asymmetry between the two stroke directions (sign of the increment);
* ``where``: the correlation of ``|r|`` with CV, where along the travel the residual's
  energy sits (a stem stopped short of its upper travel bound leaves a residual only at
  high CV);

and for each pair of residuals ``corr``, the correlation between them. A correlation whose
standard deviations vanish is 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import NotFittedError, ParameterError, check_param
from .._rng import RngLike, as_generator

__all__ = [
    "PER_RESIDUAL_FEATURES",
    "SignatureClassifier",
    "cross_validated_confusion",
    "feature_names",
    "merge_groups",
    "signature_features",
]

Array = NDArray[np.float64]

#: The features of each residual, in the order of :func:`signature_features`'s columns.
PER_RESIDUAL_FEATURES: tuple[str, ...] = ("energy", "sign", "corr_cv", "corr_dcv", "asym", "where")
_TINY = 1e-12


def feature_names(residuals: Sequence[str]) -> tuple[str, ...]:
    """Column names of :func:`signature_features` for residuals named ``residuals``.

    Examples
    --------
    >>> feature_names(["x", "flow"])[:2], feature_names(["x", "flow"])[-1]
    (('x.energy', 'x.sign'), 'x~flow.corr')
    """
    names = [f"{r}.{f}" for r in residuals for f in PER_RESIDUAL_FEATURES]
    names += [f"{a}~{b}.corr" for i, a in enumerate(residuals) for b in residuals[i + 1 :]]
    return tuple(names)


def _wmean(a: Array, w: int) -> Array:
    """Mean of ``a`` over the window of ``w`` samples ending at each sample (NaN before)."""
    c = np.concatenate(([0.0], np.cumsum(a, dtype=np.float64)))
    out = np.full(a.size, np.nan)
    out[w - 1 :] = (c[w:] - c[:-w]) / w
    return out


def _corr(mab: Array, ma: Array, mb: Array, maa: Array, mbb: Array) -> Array:
    cov = mab - ma * mb
    va = np.maximum(maa - ma * ma, 0.0)
    vb = np.maximum(mbb - mb * mb, 0.0)
    den = np.sqrt(va * vb)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(den > _TINY, cov / np.where(den > _TINY, den, 1.0), 0.0)
    return np.where(np.isnan(mab), np.nan, np.clip(c, -1.0, 1.0))


def _residual_features(r: Array, cv: Array, dcv: Array, up: Array, w: int) -> list[Array]:
    m, e = _wmean(r, w), _wmean(r * r, w)
    rms = np.sqrt(np.maximum(e, _TINY))
    mc, mcc = _wmean(cv, w), _wmean(cv * cv, w)
    md, mdd = _wmean(dcv, w), _wmean(dcv * dcv, w)
    a = np.abs(r)
    n_up, n_dn = _wmean(up, w), _wmean(1.0 - up, w)
    s_up, s_dn = _wmean(r * up, w), _wmean(r * (1.0 - up), w)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_up = np.where(n_up > 0, s_up / np.where(n_up > 0, n_up, 1.0), 0.0)
        mean_dn = np.where(n_dn > 0, s_dn / np.where(n_dn > 0, n_dn, 1.0), 0.0)
    both = (n_up > 0) & (n_dn > 0)
    asym = np.where(both, (mean_up - mean_dn) / rms, 0.0)
    return [
        np.log10(np.maximum(e, _TINY)),
        m / rms,
        _corr(_wmean(r * cv, w), m, mc, e, mcc),
        _corr(_wmean(r * dcv, w), m, md, e, mdd),
        np.where(np.isnan(m), np.nan, asym),
        _corr(_wmean(a * cv, w), _wmean(a, w), mc, e, mcc),
    ]


def signature_features(
    residuals: Mapping[str, ArrayLike] | Sequence[ArrayLike], cv: ArrayLike, window: int
) -> Array:
    """The signature features of the window of ``window`` samples ending at every sample.

    Parameters
    ----------
    residuals : mapping of str to array_like, or sequence of array_like, each (n_samples,)
        The residuals, each divided by its healthy rms, in a fixed order (a dict's order).
    cv : array_like of shape (n_samples,)
        The input that drove the valve (CV, 0..1).
    window : int
        Samples per window (>= 3).

    Returns
    -------
    ndarray of shape (n_samples, n_features)
        Row ``k`` describes samples ``k - window + 1 .. k``; rows before the first full
        window are NaN. Columns as :func:`feature_names`.

    Examples
    --------
    >>> t = np.arange(200.0)
    >>> cv = 0.5 + 0.25 * np.sin(2 * np.pi * t / 100)
    >>> f = signature_features([cv - 0.5, np.full(200, 2.0)], cv, 100)
    >>> [round(float(v), 3) for v in f[-1, [2, 7, 6]]]  # corr with CV; sign; log10(4)
    [1.0, 1.0, 0.602]
    """
    rs = list(residuals.values()) if isinstance(residuals, Mapping) else list(residuals)
    c = np.asarray(cv, dtype=np.float64)
    check_param("signature_features", "window", isinstance(window, int) and window >= 3,
                "an int >= 3", window)  # fmt: skip
    if c.ndim != 1 or c.size < window:
        raise ParameterError(
            f"The 'cv' argument must be 1-D with at least 'window' ({window}) samples. "
            f"Got shape {c.shape}."
        )
    if not rs:
        raise ParameterError("The 'residuals' argument must hold at least one residual.")
    arrs = []
    for i, r in enumerate(rs):
        a = np.asarray(r, dtype=np.float64)
        if a.shape != c.shape:
            raise ParameterError(
                f"Residual {i} must have the shape of 'cv' {c.shape}. Got {a.shape}."
            )
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"Residual {i} contains NaN or infinite values.")
        arrs.append(a)
    dcv = np.concatenate(([0.0], np.diff(c)))
    up = (dcv > 0).astype(np.float64)
    cols: list[Array] = []
    for a in arrs:
        cols += _residual_features(a, c, dcv, up, window)
    for i, a in enumerate(arrs):
        for b in arrs[i + 1 :]:
            ma, mb = _wmean(a, window), _wmean(b, window)
            cols.append(_corr(_wmean(a * b, window), ma, mb, _wmean(a * a, window),
                              _wmean(b * b, window)))  # fmt: skip
    return np.column_stack(cols)


@dataclass(eq=False)
class SignatureClassifier:
    """Linear discriminant analysis with a shrunk pooled covariance (numpy only).

    The features are standardised on the training set; each class is a Gaussian with its
    own mean and a covariance shared by all classes, ``(1 - shrinkage) S + shrinkage
    (trace S / p) I`` with ``S`` the pooled within-class covariance (shrinkage keeps it
    well conditioned when features are nearly collinear). Priors are equal: a fault the
    detector sees in more training windows is not favoured. Posteriors are the softmax of
    the discriminants. Deterministic: it has no random state.

    Parameters
    ----------
    shrinkage : float
        0..1 (default 0.1).

    Attributes
    ----------
    classes_ : tuple of str
    means_ : ndarray of shape (n_classes, n_features)
        Class means of the standardised features.
    """

    shrinkage: float = 0.1
    classes_: tuple[str, ...] = field(default=(), init=False)
    means_: Array = field(default_factory=lambda: np.zeros((0, 0)), init=False)
    _center: Array = field(default_factory=lambda: np.zeros(0), init=False, repr=False)
    _scale: Array = field(default_factory=lambda: np.zeros(0), init=False, repr=False)
    _coef: Array = field(default_factory=lambda: np.zeros((0, 0)), init=False, repr=False)
    _icpt: Array = field(default_factory=lambda: np.zeros(0), init=False, repr=False)

    def __post_init__(self) -> None:
        s = self.shrinkage
        ok = isinstance(s, int | float) and not isinstance(s, bool) and 0 <= s <= 1
        check_param("SignatureClassifier", "shrinkage", ok, "a number in 0..1", s)

    def fit(self, features: ArrayLike, labels: Sequence[str]) -> SignatureClassifier:
        """Fit to ``features`` (n_samples, n_features) with one label per row; returns self."""
        x = np.asarray(features, dtype=np.float64)
        y = np.asarray([str(v) for v in labels])
        if x.ndim != 2 or x.shape[0] != y.size or x.shape[0] < 2:
            raise ParameterError(
                "The 'features' argument must be 2-D with one row per label. "
                f"Got shape {x.shape} for {y.size} labels."
            )
        if not np.all(np.isfinite(x)):
            raise ParameterError("The 'features' argument contains NaN or infinite values.")
        classes = tuple(dict.fromkeys(y.tolist()))
        if len(classes) < 2:
            raise ParameterError("SignatureClassifier needs at least two classes to fit.")
        self._center = x.mean(axis=0)
        sd = x.std(axis=0)
        self._scale = np.where(sd > _TINY, sd, 1.0)
        z = (x - self._center) / self._scale
        means = np.array([z[y == c].mean(axis=0) for c in classes])
        dev = z - means[[classes.index(v) for v in y.tolist()]]
        p = z.shape[1]
        cov = dev.T @ dev / max(z.shape[0] - len(classes), 1)
        cov = (1 - self.shrinkage) * cov + self.shrinkage * (np.trace(cov) / p) * np.eye(p)
        prec = np.linalg.solve(cov + 1e-9 * np.eye(p), np.eye(p))
        self._coef = means @ prec
        self._icpt = -0.5 * np.sum(self._coef * means, axis=1)
        self.classes_, self.means_ = classes, means
        return self

    def _z(self, features: ArrayLike) -> Array:
        if not self.classes_:
            raise NotFittedError("This SignatureClassifier is not fitted yet; call fit first.")
        x = np.atleast_2d(np.asarray(features, dtype=np.float64))
        if x.shape[1] != self._center.size:
            raise ParameterError(
                f"The 'features' argument must have {self._center.size} columns. Got {x.shape[1]}."
            )
        return (x - self._center) / self._scale

    def decision_function(self, features: ArrayLike) -> Array:
        """Linear discriminants, shape (n_samples, n_classes)."""
        return self._z(features) @ self._coef.T + self._icpt

    def predict_proba(self, features: ArrayLike) -> Array:
        """Posterior probability of each class (equal priors), shape (n_samples, n_classes)."""
        d = self.decision_function(features)
        d -= d.max(axis=1, keepdims=True)
        e = np.exp(d)
        return e / e.sum(axis=1, keepdims=True)

    def predict(self, features: ArrayLike) -> list[str]:
        """The most probable class of each row."""
        return [self.classes_[i] for i in np.argmax(self.decision_function(features), axis=1)]


def cross_validated_confusion(
    features: ArrayLike,
    labels: Sequence[str],
    record_ids: ArrayLike,
    *,
    folds: int = 5,
    shrinkage: float = 0.1,
    rng: RngLike = 0,
) -> tuple[tuple[str, ...], NDArray[np.int64]]:
    """Confusion of :class:`SignatureClassifier` over ``folds`` folds of whole records.

    Windows of one record overlap and share its noise, so a fold holds whole records
    (``record_ids``), shuffled by ``rng`` and dealt round-robin within each class.

    Returns
    -------
    classes : tuple of str
        Row and column labels, in order of first appearance.
    confusion : ndarray of int, shape (n_classes, n_classes)
        ``confusion[i, j]``: windows of class ``i`` classified as ``j`` when held out.
    """
    x = np.asarray(features, dtype=np.float64)
    y = np.asarray([str(v) for v in labels])
    ids = np.asarray(record_ids)
    check_param("cross_validated_confusion", "folds", isinstance(folds, int) and folds >= 2,
                "an int >= 2", folds)  # fmt: skip
    if ids.shape != y.shape or x.shape[0] != y.size:
        raise ParameterError("'features', 'labels' and 'record_ids' must have one row each.")
    gen = as_generator(rng)
    classes = tuple(dict.fromkeys(y.tolist()))
    fold_of: dict[object, int] = {}
    for c in classes:
        recs = list(dict.fromkeys(ids[y == c].tolist()))
        order = gen.permutation(len(recs))
        for j, i in enumerate(order):
            fold_of[recs[i]] = j % folds
    fold = np.array([fold_of[v] for v in ids.tolist()])
    conf = np.zeros((len(classes), len(classes)), dtype=np.int64)
    for k in range(folds):
        test = fold == k
        train = ~test
        if not test.any() or len(set(y[train].tolist())) < 2:
            continue
        clf = SignatureClassifier(shrinkage).fit(x[train], y[train].tolist())
        pred = clf.predict(x[test])
        for t, p in zip(y[test].tolist(), pred, strict=True):
            conf[classes.index(t), classes.index(p)] += 1
    return classes, conf


def merge_groups(
    classes: Sequence[str], confusion: ArrayLike, level: float
) -> tuple[tuple[str, ...], ...]:
    """Merge classes that a confusion matrix cannot tell apart into groups.

    The *mutual confusion* of two groups ``a`` and ``b`` is the share of ``a``'s windows
    classified as ``b`` plus the share of ``b``'s classified as ``a`` (rows normalised).
    The pair with the largest mutual confusion is merged while it reaches ``level``
    (their rows and columns summed), until no pair does.

    Parameters
    ----------
    classes : sequence of str
    confusion : array_like of shape (n, n)
        Counts, rows the true class, columns the predicted one.
    level : float
        Mutual confusion (0..2) at which two groups merge.

    Returns
    -------
    tuple of tuples of str
        The groups, each in the order of ``classes``, ordered by their first member.

    Examples
    --------
    >>> merge_groups(["a", "b", "c"], [[6, 4, 0], [3, 7, 0], [0, 1, 9]], 0.5)
    (('a', 'b'), ('c',))
    """
    names = [str(c) for c in classes]
    c = np.asarray(confusion, dtype=np.float64)
    if c.shape != (len(names), len(names)) or np.any(c < 0):
        raise ParameterError(
            f"The 'confusion' argument must be a ({len(names)}, {len(names)}) matrix of "
            f"counts >= 0. Got shape {c.shape}."
        )
    check_param("merge_groups", "level", isinstance(level, int | float) and 0 < level <= 2,
                "a number in (0, 2]", level)  # fmt: skip
    groups: list[list[int]] = [[i] for i in range(len(names))]
    while len(groups) > 1:
        g = np.array([[c[np.ix_(a, b)].sum() for b in groups] for a in groups])
        share = g / np.maximum(g.sum(axis=1, keepdims=True), _TINY)
        mutual = share + share.T
        np.fill_diagonal(mutual, -1.0)
        i, j = np.unravel_index(int(np.argmax(mutual)), mutual.shape)
        if mutual[i, j] < level:
            break
        a, b = min(i, j), max(i, j)
        groups[a] = sorted(groups[a] + groups[b])
        del groups[b]
    groups.sort(key=lambda m: m[0])
    return tuple(tuple(names[i] for i in m) for m in groups)
