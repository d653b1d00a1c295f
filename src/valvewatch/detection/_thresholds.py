"""Threshold rules: a common threshold, and a one-class threshold for healthy data only.

One-class rule
--------------
The faulty data that the paper's classifier learns from are seldom available in a plant.
:class:`OneClassThreshold` needs healthy windows only: a window is faulty when its
statistic exceeds a threshold calibrated on held-out healthy windows to a chosen
false-alarm rate ``alpha`` (default 1 %).

The threshold is an order statistic of the ``n`` calibration scores (split-conformal):
with ``s_(1) <= ... <= s_(n)``, the threshold is ``s_(k)`` with
``k = ceil((n + 1) (1 - alpha))``. If a fresh healthy window is exchangeable with the
calibration windows, it exceeds ``s_(k)`` with probability at most ``alpha``, whatever the
distribution of the statistic. Given the calibration set, the false-alarm rate of the rule
is itself random, distributed ``Beta(n + 1 - k, k)``; its 95 % interval is reported as
``far_interval_``. With ``confidence=c`` the smallest ``k`` is used whose false-alarm rate
is at most ``alpha`` with probability ``c`` (a guarantee for this calibration set rather
than on average over calibration sets); it needs more windows and gives a higher threshold.

Statistics
----------
``'residual'`` : ``E_r``, the residual energy of the window (the default).
``'normalised'`` : ``E_r / (a + b * E_uc)``, the residual energy divided by its expected
    healthy value for the window's input excitation ``E_uc`` (the centred input energy);
    ``a, b >= 0`` are fitted by least squares on the calibration windows. A healthy model
    errs more when the valve moves more; this statistic removes that dependence.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError, check_param
from ._base import DecisionRule, as_features, check_labels
from ._energies import WindowEnergies

__all__ = [
    "STATISTICS",
    "CommonThreshold",
    "ConformalThreshold",
    "OneClassThreshold",
    "conformal_threshold",
    "min_calibration_windows",
]

STATISTICS: tuple[str, ...] = ("residual", "normalised")
_FEATURE_NAMES = ("input", "output", "residual", "input_centred", "output_centred")


class ConformalThreshold:
    """An order-statistic threshold and what it promises (see module docs).

    Attributes
    ----------
    threshold : float
        ``s_(k)``, the k-th smallest calibration score.
    k, n : int
        Rank of the threshold and number of calibration scores.
    false_alarm_rate : float
        The rate asked for.
    expected_far : float
        ``(n + 1 - k) / (n + 1)``: the mean false-alarm rate over calibration sets (<= alpha).
    far_interval : tuple of float
        Central 95 % interval of the false-alarm rate given this calibration set.
    """

    def __init__(
        self,
        threshold: float,
        k: int,
        n: int,
        false_alarm_rate: float,
        confidence: float | None,
        far_interval: tuple[float, float] | None = None,
    ) -> None:
        self.threshold = float(threshold)
        self.k = int(k)
        self.n = int(n)
        self.false_alarm_rate = float(false_alarm_rate)
        self.confidence = confidence
        self.expected_far = (n + 1 - k) / (n + 1)
        self._far_interval = far_interval

    @property
    def far_interval(self) -> tuple[float, float]:
        """Central 95 % interval of the false-alarm rate (as given, else computed when
        first asked for: it needs scipy, which a detection run need not import)."""
        if self._far_interval is None:
            from scipy import special

            a, b = self.n + 1 - self.k, self.k
            lo, hi = special.betaincinv(a, b, [0.025, 0.975])
            self._far_interval = (float(lo), float(hi))
        return self._far_interval


def _interval(v: Any) -> tuple[float, float] | None:
    """A stored false-alarm rate interval (None if absent: it is then computed)."""
    if v is None:
        return None
    lo, hi = (float(x) for x in v)
    return (lo, hi)


def _check_alpha(alpha: object, owner: str = "OneClassThreshold") -> float:
    ok = isinstance(alpha, int | float | np.floating) and not isinstance(alpha, bool)
    ok = ok and bool(0 < alpha < 1)  # type: ignore[operator]
    check_param(owner, "false_alarm_rate", ok, "a fraction in (0, 1)", alpha)
    return float(alpha)  # type: ignore[arg-type]


def _check_confidence(confidence: object, owner: str = "OneClassThreshold") -> None:
    if confidence is not None:
        ok = isinstance(confidence, int | float | np.floating)
        ok = ok and not isinstance(confidence, bool) and bool(0 < confidence < 1)  # type: ignore[operator]
        check_param(owner, "confidence", ok, "a fraction in (0, 1) or None", confidence)


def min_calibration_windows(alpha: float, confidence: float | None = None) -> int:
    """Fewest healthy calibration windows with which rate ``alpha`` can be guaranteed.

    Examples
    --------
    >>> min_calibration_windows(0.01), min_calibration_windows(0.01, confidence=0.95)
    (99, 299)
    """
    alpha = _check_alpha(alpha, "min_calibration_windows")
    _check_confidence(confidence, "min_calibration_windows")
    if confidence is None:
        return math.ceil(1.0 / alpha) - 1
    # k = n (the largest score): FAR ~ Beta(1, n); need P(FAR <= alpha) = 1-(1-alpha)^n >= c
    return math.ceil(math.log(1.0 - confidence) / math.log(1.0 - alpha))


def conformal_threshold(
    scores: ArrayLike, false_alarm_rate: float = 0.01, confidence: float | None = None
) -> ConformalThreshold:
    """Order-statistic threshold of healthy calibration ``scores`` for a false-alarm rate.

    Parameters
    ----------
    scores : array_like of shape (n,)
        Statistic of each healthy calibration window.
    false_alarm_rate : float
        Wanted rate ``alpha`` of faulty verdicts on healthy windows (default 0.01).
    confidence : float, optional
        If given (e.g. 0.95), choose the threshold so that the rate is at most ``alpha``
        with this probability for this calibration set; otherwise the rate is at most
        ``alpha`` on average (the classic conformal guarantee).

    Returns
    -------
    ConformalThreshold

    Examples
    --------
    >>> t = conformal_threshold(range(1, 200), 0.01)
    >>> t.k, t.threshold
    (198, 198.0)
    """
    alpha = _check_alpha(false_alarm_rate)
    _check_confidence(confidence)
    s = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    n = s.size
    if not np.all(np.isfinite(s)):
        raise ParameterError("The calibration scores contain NaN or infinite values.")
    need = min_calibration_windows(alpha, confidence)
    if n < need:
        raise ParameterError(
            f"A false-alarm rate of {alpha:g} needs at least {need} healthy calibration windows"
            f"{'' if confidence is None else f' at confidence {confidence:g}'}; got {n}. "
            "Use more healthy data, sliding windows (a smaller step) or a larger rate."
        )
    if confidence is None:
        k = math.ceil((n + 1) * (1.0 - alpha))
    else:
        from scipy import special

        ks = np.arange(1, n + 1)
        ok_k = special.betainc(n + 1 - ks, ks, alpha) >= confidence
        k = int(ks[np.argmax(ok_k)])
    k = min(max(k, 1), n)
    return ConformalThreshold(s[k - 1], k, n, alpha, confidence)


def _statistic_inputs(e: WindowEnergies, statistic: str) -> None:
    if statistic == "normalised" and np.any(~np.isfinite(e.input_centred)):
        raise ParameterError(
            "The 'normalised' statistic needs the centred input energy; pass WindowEnergies, "
            "not a plain (n, 3) array."
        )


class OneClassThreshold(DecisionRule):
    """Threshold on the residual energy calibrated on healthy windows only.

    Parameters
    ----------
    false_alarm_rate : float
        Wanted fraction of healthy windows called faulty (default 0.01).
    statistic : {'residual', 'normalised'}
        What is thresholded (see module docs); default the residual energy ``E_r``.
    confidence : float, optional
        Make the rate hold with this probability for the calibration set used
        (default: on average, the classic conformal guarantee).

    Attributes
    ----------
    calibration_ : ConformalThreshold
        The calibrated threshold, its rank and the interval of its false-alarm rate.
    scale_ : tuple of float
        ``(a, b)`` of the normalised statistic (``(1, 0)`` for 'residual').
    """

    kind = "one-class"

    def __init__(
        self,
        false_alarm_rate: float = 0.01,
        *,
        statistic: str = "residual",
        confidence: float | None = None,
    ) -> None:
        self.false_alarm_rate = false_alarm_rate
        self.statistic = statistic
        self.confidence = confidence
        self.calibration_: ConformalThreshold | None = None
        self.scale_: tuple[float, float] | None = None
        self.calibration_step_: int | None = None

    def _check_params(self) -> None:
        _check_alpha(self.false_alarm_rate)
        check_param(
            "OneClassThreshold",
            "statistic",
            self.statistic in STATISTICS,
            f"one of {STATISTICS}",
            self.statistic,
        )

    def _stat(self, e: WindowEnergies, scale: tuple[float, float]) -> NDArray[np.float64]:
        if self.statistic == "residual":
            return np.asarray(e.residual, dtype=np.float64)
        a, b = scale
        return np.asarray(e.residual / (a + b * e.input_centred), dtype=np.float64)

    def fit(
        self, energies: WindowEnergies | ArrayLike, labels: ArrayLike | None = None
    ) -> OneClassThreshold:
        """Calibrate on healthy windows.

        Parameters
        ----------
        energies : WindowEnergies or array_like of shape (n_windows, 3)
            Energies of held-out healthy windows (not the data the predictor was trained on).
        labels : ignored
            Present for the common ``fit(X, y)`` shape; all windows are taken as healthy.

        Returns
        -------
        OneClassThreshold
            ``self``, calibrated.
        """
        self._check_params()
        e = as_features(energies)
        _statistic_inputs(e, self.statistic)
        scale = (1.0, 0.0)
        if self.statistic == "normalised":
            design = np.c_[np.ones(len(e)), e.input_centred]
            coef, *_ = np.linalg.lstsq(design, e.residual, rcond=None)
            a = max(float(coef[0]), 1e-3 * float(np.median(e.residual)) + 1e-15)
            scale = (a, max(float(coef[1]), 0.0))
        self.calibration_ = conformal_threshold(
            self._stat(e, scale), self.false_alarm_rate, self.confidence
        )
        self.scale_ = scale
        return self

    @property
    def threshold_(self) -> float:
        self._require_fitted("calibration_")
        assert self.calibration_ is not None
        return self.calibration_.threshold

    def score(self, energies: WindowEnergies | ArrayLike) -> NDArray[np.float64]:
        """The statistic of each window (residual energy, or its normalised form)."""
        self._require_fitted("calibration_")
        assert self.scale_ is not None
        e = as_features(energies)
        _statistic_inputs(e, self.statistic)
        return self._stat(e, self.scale_)

    def to_dict(self) -> dict[str, Any]:
        self._require_fitted("calibration_")
        c = self.calibration_
        assert c is not None and self.scale_ is not None
        return {
            "rule": self.kind,
            "statistic": self.statistic,
            "threshold": c.threshold,
            "false_alarm_rate": c.false_alarm_rate,
            "confidence": c.confidence,
            "calibration_windows": c.n,
            "rank": c.k,
            "expected_false_alarm_rate": c.expected_far,
            "false_alarm_rate_interval": list(c.far_interval),
            "scale": list(self.scale_),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> OneClassThreshold:
        """Rebuild a calibrated rule from :meth:`to_dict`."""
        try:
            rule = cls(
                float(d["false_alarm_rate"]),
                statistic=str(d["statistic"]),
                confidence=None if d.get("confidence") is None else float(d["confidence"]),
            )
            rule._check_params()
            rule.calibration_ = ConformalThreshold(
                float(d["threshold"]),
                int(d["rank"]),
                int(d["calibration_windows"]),
                rule.false_alarm_rate,
                rule.confidence,
                _interval(d.get("false_alarm_rate_interval")),
            )
            a, b = d.get("scale", (1.0, 0.0))
            rule.scale_ = (float(a), float(b))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"the one-class rule description is incomplete ({exc})") from exc
        return rule


class CommonThreshold(DecisionRule):
    """A single threshold on one energy: the paper's remark that one would have sufficed.

    Parameters
    ----------
    threshold : float, optional
        Use this threshold; otherwise :meth:`fit` learns it from labelled windows.
    feature : str
        Energy that is thresholded: 'residual' (default), 'input', 'output',
        'input_centred' or 'output_centred'.

    Notes
    -----
    :meth:`fit` picks the threshold with the fewest training errors; among equally good
    ones, the middle of the widest gap between sorted scores (geometric mean of its ends,
    as energies are positive).
    """

    kind = "threshold"
    from_threshold_alone = True

    def __init__(self, threshold: float | None = None, *, feature: str = "residual") -> None:
        self.threshold = threshold
        self.feature = feature
        self.fitted_threshold_: float | None = None
        self.training_accuracy_: float | None = None

    def _check_params(self) -> None:
        check_param(
            "CommonThreshold",
            "feature",
            self.feature in _FEATURE_NAMES,
            f"one of {_FEATURE_NAMES}",
            self.feature,
        )
        t = self.threshold
        if t is not None:
            check_param(
                "CommonThreshold",
                "threshold",
                isinstance(t, int | float) and math.isfinite(t),
                "a finite number or None",
                t,
            )

    def fit(self, energies: WindowEnergies | ArrayLike, labels: ArrayLike) -> CommonThreshold:
        """Learn the threshold from labelled windows (True = faulty)."""
        self._check_params()
        e = as_features(energies)
        lab = check_labels(labels, len(e), "CommonThreshold")
        s = np.asarray(getattr(e, self.feature), dtype=np.float64)
        order = np.argsort(s, kind="stable")
        ss, ll = s[order], lab[order]
        n = ss.size
        # threshold just below ss[i] (i = 0..n): windows i.. are called faulty
        healthy_above = (~ll)[::-1].cumsum()[::-1]
        faulty_below = np.r_[0, ll.cumsum()]
        errors = np.r_[healthy_above, 0] + faulty_below
        gaps = np.r_[0.0, np.diff(ss), 0.0]
        best = np.flatnonzero(errors == errors.min())
        i = int(best[np.argmax(gaps[best])])
        if i == 0:
            thr = ss[0] - abs(ss[0]) * 1e-9 - 1e-300
        elif i == n:
            thr = ss[-1]
        else:
            lo, hi = ss[i - 1], ss[i]
            thr = math.sqrt(lo * hi) if lo > 0 else 0.5 * (lo + hi)
        self.fitted_threshold_ = float(thr)
        self.training_accuracy_ = float(1.0 - errors[i] / n)
        return self

    @property
    def threshold_(self) -> float:
        if self.threshold is not None:
            return float(self.threshold)
        self._require_fitted("fitted_threshold_")
        assert self.fitted_threshold_ is not None
        return self.fitted_threshold_

    def score(self, energies: WindowEnergies | ArrayLike) -> NDArray[np.float64]:
        """The thresholded energy of each window."""
        self._check_params()
        e = as_features(energies)
        s = np.asarray(getattr(e, self.feature), dtype=np.float64)
        if np.any(~np.isfinite(s)):
            raise ParameterError(f"The '{self.feature}' energy is not available for these windows.")
        return s

    @classmethod
    def from_threshold(cls, threshold: float) -> CommonThreshold:
        """The rule with this threshold on the residual energy."""
        rule = cls(threshold)
        rule._check_params()
        return rule

    def to_dict(self) -> dict[str, Any]:
        return {
            "rule": self.kind,
            "feature": self.feature,
            "threshold": self.threshold_,
            "training_accuracy": self.training_accuracy_,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CommonThreshold:
        """Rebuild the rule from :meth:`to_dict`."""
        try:
            rule = cls(float(d["threshold"]), feature=str(d.get("feature", "residual")))
            rule._check_params()
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"the threshold rule description is incomplete ({exc})") from exc
        return rule
