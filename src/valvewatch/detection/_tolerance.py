"""A one-class threshold whose false-alarm rate holds from a short healthy record.

Why the order statistic fails on short records
----------------------------------------------
:class:`OneClassThreshold` takes an order statistic of healthy calibration windows. A
held-out record of a few thousand samples holds only a handful of separate 160-sample
windows; the sliding windows it is calibrated on overlap and are nearly copies, so the
"1 %" threshold is in effect the largest of about five windows. Worse, the free-run error
of a recurrent predictor on new inputs is not seen in a short record at all: a network can
fit the few hundred input levels of its training record to the noise floor and still err
badly on input sequences it has not met. Both effects make the false-alarm rate on fresh
healthy data many times the rate asked for (see ``docs/detection.md``).

The tolerance threshold
-----------------------
:class:`ToleranceThreshold` models the healthy residual of a window as

    r = d + e,

* ``e``: a stationary Gaussian process with the mean, variance and autocorrelation of the
  held-out (validation) residual (out of sample, so it contains the measurement noise
  and the part of the model error that the data show). Its variance is replaced by an
  upper confidence bound at ``confidence`` (default 95 %) from the effective number of
  independent samples of a correlated record, ``n_eff = n / (1 + 2 sum_h rho(h)^2)``
  (Bartlett): ``sigma2_ucb = s2 * n_eff / chi2.ppf(1 - confidence, n_eff)``.
* ``d``: the error of the model on inputs it has not seen, estimated without new data
  from *reference fits* of the same network structure (:func:`fit_references`): some
  trained on the same record from other random starts, some on the record less one
  block of it. On *surrogate inputs* (new input sequences with the statistics of the
  recorded input: its levels and hold times re-drawn independently when the input is
  piecewise constant, else an amplitude-adjusted phase-randomised surrogate) the
  difference between a reference fit's free-run prediction and the model's is a sample
  of how differently fits of these data behave on new inputs: a direct, data-driven
  measure of the model error that a short record leaves. With no reference fits ``d``
  is the mean residual alone.

Given ``d`` for a window, ``E_r = |d + e|^2`` is a (non-central) quadratic form of a
Gaussian vector with covariance ``Sigma = sigma2_ucb * R`` (``R`` the Toeplitz matrix of
the autocorrelation); its mean is ``tr Sigma + |d|^2``, its variance
``2 tr Sigma^2 + 4 d' Sigma d``. Each window's distribution is approximated by the
distribution with these two moments and the third cumulant (a shifted gamma, Pearson
type III; exact for white noise and ``d = 0``: ``sigma^2 chi^2_n``). The threshold is
the ``1 - alpha`` quantile of the mixture of these distributions over the surrogate
windows of all reference fits: the model's error on new data is taken to be like one of
theirs, not knowing which. (On a development set of 16 simulated training records,
neither the median over references nor references of one kind alone kept every
record's rate at most 2 %; the mixture over both kinds did; see ``docs/detection.md``.)

When the held-out data hold enough separate windows (at least
``min_calibration_windows(alpha, confidence)``, 299 at 1 % and 95 %), the empirical
order statistic of the consecutive held-out windows at that confidence is used instead:
it needs no model of the residual.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError, check_param
from ._base import DecisionRule, as_features
from ._energies import DEFAULT_WINDOW, WindowEnergies
from ._predictor import Predictor, free_run, residual
from ._references import fit_references, surrogate_input
from ._residual_process import ResidualProcess, quadratic_form_quantile
from ._thresholds import conformal_threshold, min_calibration_windows

__all__ = [
    "ResidualProcess",
    "ToleranceThreshold",
    "calibrate_tolerance_rule",
    "fit_references",
    "quadratic_form_quantile",
    "surrogate_input",
]

logger = logging.getLogger(__name__)

#: Surrogate samples per reference fit (400 windows of 160 samples).
SURROGATE_SAMPLES = 64000


def _check_fraction(owner: str, name: str, v: object) -> float:
    ok = isinstance(v, int | float) and not isinstance(v, bool) and 0 < v < 1
    check_param(owner, name, ok, "a fraction in (0, 1)", v)
    return float(v)  # type: ignore[arg-type]


class ToleranceThreshold(DecisionRule):
    """Residual-energy threshold from a model of the healthy residual (see module docs).

    Parameters
    ----------
    false_alarm_rate : float
        Wanted fraction of healthy windows called faulty (default 0.01).
    confidence : float
        Confidence of the upper bound on the residual variance, and of the empirical
        order statistic when enough held-out windows exist (default 0.95).

    Attributes
    ----------
    threshold_ : float
        Residual energy above which a window is faulty.
    method_ : str
        'model' (residual process and reference fits) or 'empirical' (order statistic).
    details_ : dict
        What the threshold was derived from (see :meth:`to_dict`).
    """

    kind = "tolerance"

    def __init__(self, false_alarm_rate: float = 0.01, *, confidence: float = 0.95) -> None:
        self.false_alarm_rate = false_alarm_rate
        self.confidence = confidence
        self.fitted_threshold_: float | None = None
        self.method_: str | None = None
        self.details_: dict[str, Any] = {}

    def _check_params(self) -> None:
        _check_fraction("ToleranceThreshold", "false_alarm_rate", self.false_alarm_rate)
        _check_fraction("ToleranceThreshold", "confidence", self.confidence)

    def fit_residuals(
        self,
        residuals: Sequence[ArrayLike],
        *,
        window: int = DEFAULT_WINDOW,
        disagreements: Sequence[ArrayLike] | None = None,
    ) -> ToleranceThreshold:
        """Calibrate from held-out healthy residuals.

        Parameters
        ----------
        residuals : sequence of array_like
            Free-run residual (fraction of stroke) of each held-out healthy segment.
        window : int
            Samples per window, as detection will use.
        disagreements : sequence of array_like, optional
            For each reference fit, its free-run prediction minus the model's on a
            surrogate input (fraction of stroke); the model-error part ``d``.

        Returns
        -------
        ToleranceThreshold
            ``self``, calibrated.
        """
        self._check_params()
        alpha, conf = float(self.false_alarm_rate), float(self.confidence)
        w = int(window)
        check_param("ToleranceThreshold", "window", w >= 2, "an integer >= 2", window)
        segs = [np.asarray(r, dtype=np.float64).ravel() for r in residuals]
        proc = ResidualProcess(segs, w, conf)
        sep = [s[: s.size // w * w].reshape(-1, w) for s in segs if s.size >= w]
        energies = np.concatenate([(b**2).sum(axis=1) for b in sep]) if sep else np.zeros(0)
        need = min_calibration_windows(alpha, conf)
        details: dict[str, Any] = {
            "held_out_samples": proc.n,
            "held_out_windows": int(energies.size),
            "residual_mean": proc.mean,
            "residual_variance": proc.variance,
            "residual_variance_ucb": proc.variance_ucb,
            "effective_samples": proc.n_eff,
            "references": 0 if disagreements is None else len(disagreements),
        }
        lag = np.arange(w)
        cov = proc.variance_ucb * proc.acf[np.abs(lag[:, None] - lag[None, :])]
        if disagreements:
            blocks = []
            for dis in disagreements:
                d = np.asarray(dis, dtype=np.float64).ravel()
                d = d[w : d.size // w * w]  # the first window is the start transient
                if d.size < w:
                    raise ParameterError(f"each disagreement record needs at least {2 * w} samples")
                blocks.append(d.reshape(-1, w) + proc.mean)
            per_ref = [quadratic_form_quantile(1.0 - alpha, cov, b) for b in blocks]
            model_thr = quadratic_form_quantile(1.0 - alpha, cov, np.concatenate(blocks))
            details["reference_thresholds"] = [float(q) for q in per_ref]
        else:
            model_thr = quadratic_form_quantile(1.0 - alpha, cov, np.full((1, w), proc.mean))
        details["model_threshold"] = model_thr
        if energies.size >= need:
            emp = conformal_threshold(energies, alpha, conf)
            details["empirical_threshold"] = emp.threshold
            self.fitted_threshold_, self.method_ = emp.threshold, "empirical"
        else:
            self.fitted_threshold_, self.method_ = model_thr, "model"
        self.details_ = details
        return self

    @property
    def threshold_(self) -> float:
        self._require_fitted("fitted_threshold_")
        assert self.fitted_threshold_ is not None
        return self.fitted_threshold_

    def score(self, energies: WindowEnergies | ArrayLike) -> NDArray[np.float64]:
        """The residual energy of each window."""
        return np.asarray(as_features(energies).residual, dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        self._require_fitted("fitted_threshold_")
        return {
            "rule": self.kind,
            "statistic": "residual",
            "method": self.method_,
            "threshold": self.threshold_,
            "false_alarm_rate": float(self.false_alarm_rate),
            "confidence": float(self.confidence),
            "calibration_windows": self.details_.get("held_out_windows"),
            **{k: v for k, v in self.details_.items() if k != "held_out_windows"},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ToleranceThreshold:
        """Rebuild a calibrated rule from :meth:`to_dict`."""
        try:
            rule = cls(float(d["false_alarm_rate"]), confidence=float(d["confidence"]))
            rule._check_params()
            thr = float(d["threshold"])
            method = str(d["method"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"the tolerance rule description is incomplete ({exc})") from exc
        if not (math.isfinite(thr) and thr > 0) or method not in ("model", "empirical"):
            raise ModelFileError(
                f"the tolerance rule has threshold {thr!r} and method {method!r}; expected a "
                "positive finite threshold and 'model' or 'empirical'"
            )
        rule.fitted_threshold_, rule.method_ = thr, method
        keep = ("rule", "statistic", "method", "threshold", "false_alarm_rate", "confidence")
        rule.details_ = {k: v for k, v in d.items() if k not in keep}
        rule.details_["held_out_windows"] = d.get("calibration_windows")
        return rule


def _segments(u: ArrayLike, segments: Sequence[tuple[int, int]] | None) -> list[tuple[int, int]]:
    n = np.asarray(u).shape[-1]
    return [(0, n)] if segments is None else [(int(a), int(b)) for a, b in segments]


def calibrate_tolerance_rule(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    *,
    false_alarm_rate: float = 0.01,
    confidence: float = 0.95,
    window: int = DEFAULT_WINDOW,
    segments: Sequence[tuple[int, int]] | None = None,
    references: Sequence[Predictor] = (),
    surrogate_from: Sequence[ArrayLike] | None = None,
    surrogate_samples: int = SURROGATE_SAMPLES,
    rng: np.random.Generator | int | None = 0,
    extra: ArrayLike | None = None,
) -> ToleranceThreshold:
    """Calibrate :class:`ToleranceThreshold` on a held-out healthy record.

    Parameters
    ----------
    predictor : Predictor
        The trained model of the healthy valve.
    u, y : array_like of shape (n_samples,)
        Held-out healthy record (normalised input, measured position), not trained on.
    false_alarm_rate, confidence : float
        See :class:`ToleranceThreshold`.
    window : int
        Samples per window, as detection will use (default 160).
    segments : sequence of (start, stop), optional
        Contiguous pieces of the held-out record; the predictor runs free on each.
    references : sequence of Predictor
        Reference fits (see :func:`fit_references`); none: the residual process alone.
    surrogate_from : sequence of array_like, optional
        Recorded inputs the surrogate inputs imitate (default: the held-out input); pass
        the training and held-out inputs together.
    surrogate_samples : int
        Surrogate samples per reference fit (default 64000, 400 windows).
    rng : numpy.random.Generator, int or None
        Random source of the surrogate inputs (default 0: one answer per record).
    extra : array_like of shape (n_samples, n_extra), optional
        The extra measured inputs of a multi-input predictor; it takes no references.

    Returns
    -------
    ToleranceThreshold
    """
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    ea = None if extra is None else np.asarray(extra, dtype=np.float64)
    segs = [(a, b) for a, b in _segments(ua, segments) if b - a > 2]
    res = [
        residual(predictor, ua[a:b], ya[a:b], None if ea is None else ea[a:b])[0] for a, b in segs
    ]
    disagreements = None
    if references and ea is not None:
        raise ParameterError(
            "The 'references' of calibrate_tolerance_rule are for a single-input predictor; "
            "a predictor with extra inputs is calibrated from its residual process alone."
        )
    if references:
        src = surrogate_from if surrogate_from is not None else [ua[a:b] for a, b in segs]
        g = np.random.default_rng(rng)
        y0 = float(ya[segs[0][0]]) if segs else 0.5
        disagreements = []
        for ref in references:
            us = surrogate_input(src, int(surrogate_samples), g)
            yinit = np.full(us.size, y0)
            disagreements.append(free_run(ref, us, yinit) - free_run(predictor, us, yinit))
    rule = ToleranceThreshold(false_alarm_rate, confidence=confidence)
    rule.fit_residuals(res, window=window, disagreements=disagreements)
    rule.remember_calibration(predictor, window)
    logger.info(
        "tolerance threshold %.4g (%s) from %d held-out samples and %d reference fits",
        rule.threshold_,
        rule.method_,
        rule.details_["held_out_samples"],
        len(references),
    )
    return rule
