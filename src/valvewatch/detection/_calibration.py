"""Calibrating the one-class rule on a healthy record, and storing it with a model.

A plant seldom has faulty data, so the rule that ships with a trained model is the
one-class threshold, calibrated on healthy data that the predictor was *not* fitted to.
A held-out healthy record of a few thousand samples gives only a dozen consecutive
160-sample windows, too few for an order statistic at 1 %; calibration therefore uses
sliding windows (by default a step of ``window // 16``, 10 samples for 160, or less
when the record is short). Overlapping
windows are not independent, so the guarantee of the order statistic is approximate for
them; the false-alarm rate measured on fresh windows is reported by ``reproduce
small-faults`` and in the tests.

The model file keeps the calibrated rule in its ``detector`` field as::

    {"rule": "one-class", "statistic": "residual", "threshold": ., "false_alarm_rate": .,
     "confidence": null, "calibration_windows": n, "rank": k, ...,
     "window": 160, "calibration_step": 10, "restart": "segment", "dt": 0.1,
     "calibration_samples": m, "predictor_signature": [...]}

``predictor_signature`` (see :func:`~valvewatch.detection.predictor_signature`) lets
:func:`~valvewatch.detection.detect` refuse the rule for another model; files written
before it existed load without it and are not checked.

:func:`calibrate_for_training` is what ``valvewatch train`` does after fitting: by default
it calibrates the :class:`~valvewatch.detection.ToleranceThreshold` (whose rate holds from a
short record, with reference fits on the training data), or on request the one-class rule
on the held-out validation record, and says how far the rate can be trusted.
:func:`rule_from_config` reads the stored rule back and refuses another window.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError, check_param
from ._base import DecisionRule, rule_from_dict
from ._detector import RESTARTS, windowed_energies
from ._energies import DEFAULT_WINDOW, window_bounds
from ._predictor import Predictor
from ._references import fit_references
from ._thresholds import (
    STATISTICS,
    OneClassThreshold,
    _check_alpha,
    _check_confidence,
    min_calibration_windows,
)
from ._tolerance import ToleranceThreshold, calibrate_tolerance_rule

__all__ = [
    "TRAINING_CALIBRATIONS",
    "TrainingCalibration",
    "calibrate_for_training",
    "calibrate_one_class_rule",
    "detector_config",
    "rule_from_config",
    "sample_time_warning",
]

_OWNER = "calibrate_one_class_rule"


def _check_calibration_args(
    false_alarm_rate: object,
    confidence: object,
    window: object,
    step: object,
    statistic: object,
    restart: object,
    owner: str = _OWNER,
) -> None:
    """Every argument of a calibration checked before any work, each error naming it."""
    _check_alpha(false_alarm_rate, owner)
    _check_confidence(confidence, owner)
    window_bounds(0, window, step)  # type: ignore[arg-type]
    check_param(owner, "statistic", statistic in STATISTICS, f"one of {STATISTICS}", statistic)
    check_param(owner, "restart", restart in RESTARTS, f"one of {RESTARTS}", restart)


def calibrate_one_class_rule(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    *,
    false_alarm_rate: float = 0.01,
    window: int = DEFAULT_WINDOW,
    step: int | None = None,
    segments: Sequence[tuple[int, int]] | None = None,
    restart: str = "segment",
    statistic: str = "residual",
    confidence: float | None = None,
    extra: ArrayLike | None = None,
) -> OneClassThreshold:
    """Calibrate :class:`OneClassThreshold` on a healthy record.

    Parameters
    ----------
    predictor : Predictor
        The trained model of the healthy valve.
    u, y : array_like of shape (n_samples,)
        Held-out healthy record: normalised input and measured position.
    false_alarm_rate : float
        Wanted fraction of healthy windows called faulty (default 0.01).
    window : int
        Samples per window, as detection will use (default 160).
    step : int, optional
        Step between calibration windows; default ``window // 16`` (10 samples for 160),
        smaller when the record is short, so that there are at least twice as many
        windows as the false-alarm rate needs (down to a step of 1).
    segments : sequence of (start, stop), optional
        Contiguous pieces of the record.
    restart : {'segment', 'window'}
        As detection will run the predictor.
    statistic : {'residual', 'normalised'}
        The thresholded statistic.
    confidence : float, optional
        See :class:`OneClassThreshold`.
    extra : array_like of shape (n_samples, n_extra), optional
        The extra measured inputs of a multi-input predictor.

    Returns
    -------
    OneClassThreshold
        Calibrated; its ``calibration_step_`` is the step used, and it remembers the
        window length and the predictor (``window_``, ``predictor_signature_``), so that
        detection refuses it for others.

    Raises
    ------
    ParameterError
        For an argument out of range (naming it), or a record too short for the rate.
    """
    _check_calibration_args(false_alarm_rate, confidence, window, step, statistic, restart)
    need = min_calibration_windows(false_alarm_rate, confidence)
    if step is None:
        segs = segments if segments is not None else [(0, np.asarray(u).shape[-1])]
        room = sum(max(0, b - a - int(window)) for a, b in segs)
        step_ = max(1, min(int(window) // 16, room // (2 * need)))
    else:
        step_ = step
    energies, _ = windowed_energies(
        predictor, u, y, window=window, step=step_, segments=segments, restart=restart, extra=extra
    )
    if len(energies) < need:
        n = np.asarray(u).size
        raise ParameterError(
            f"calibrating a {100 * false_alarm_rate:g} % false-alarm rate needs at least "
            f"{need} healthy windows; {n} held-out samples give {len(energies)} windows of "
            f"{window} samples at a step of {step_}. Use more healthy data, a smaller step "
            "or a larger false-alarm rate."
        )
    rule = OneClassThreshold(false_alarm_rate, statistic=statistic, confidence=confidence)
    rule.fit(energies)
    rule.calibration_step_ = step_
    rule.remember_calibration(predictor, window)
    return rule


#: How ``calibrate_for_training`` calibrates: the tolerance rule (default) or the
#: order statistic of sliding held-out windows.
TRAINING_CALIBRATIONS: tuple[str, ...] = ("tolerance", "conformal")


@dataclass(frozen=True)
class TrainingCalibration:
    """The rule calibrated after training, or why there is none.

    Attributes
    ----------
    rule : ToleranceThreshold, OneClassThreshold or None
        The calibrated rule; None when the held-out record was too short.
    config : dict or None
        Its :func:`detector_config` description, for the ``detector`` of a
        :class:`~valvewatch.model.ValveModel`.
    reason : str or None
        Why no rule was calibrated.
    false_alarm_rate : float
        The rate asked for.
    window : int
        Samples per window.
    samples : int
        Samples of the held-out record.
    method : str
        ``'tolerance'`` or ``'conformal'`` (:data:`TRAINING_CALIBRATIONS`).
    references : int
        Reference networks fitted for the tolerance rule (0 when none were needed).
    """

    rule: ToleranceThreshold | OneClassThreshold | None
    config: dict[str, Any] | None
    reason: str | None
    false_alarm_rate: float
    window: int
    samples: int
    method: str = "conformal"
    references: int = 0

    @property
    def independent_windows(self) -> int:
        """Non-overlapping windows that the held-out record holds."""
        return self.samples // self.window

    @property
    def recommended_samples(self) -> int:
        """Held-out samples that give ``2 / false_alarm_rate`` separate windows."""
        return int(2 / self.false_alarm_rate) * self.window

    @property
    def short_record(self) -> bool:
        """True when the record holds fewer than ``2 / false_alarm_rate`` separate windows.

        For the conformal rule, overlapping windows then stand in for independent ones and
        the rate on fresh data may be well above the one asked for; the tolerance rule is
        built for such records.
        """
        return self.independent_windows < 2 / self.false_alarm_rate


def _pieces(
    u: NDArray[np.float64], y: NDArray[np.float64], segments: Sequence[tuple[int, int]]
) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
    keep = [(a, b) for a, b in segments if b - a > 2]
    return [u[a:b] for a, b in keep], [y[a:b] for a, b in keep]


def _tolerance_for_training(
    predictor: Predictor,
    u: NDArray[np.float64],
    y: NDArray[np.float64],
    segments: Sequence[tuple[int, int]],
    train: tuple[Sequence[ArrayLike], Sequence[ArrayLike]] | None,
    rate: float,
    window: int,
    references: int,
    rng: int,
    progress: Callable[[str], None] | None,
    extra: NDArray[np.float64] | None = None,
) -> tuple[ToleranceThreshold, int]:
    """The tolerance rule, with reference fits on ``train`` when the record needs them.

    A multi-input predictor (``extra`` given) gets no reference fits: surrogates of
    its extra inputs are not made, and the residual process alone sets the threshold.
    """
    uv, yv = _pieces(u, y, segments)
    separate = sum(x.size // window for x in uv)
    n_ref = 0 if separate >= min_calibration_windows(rate, 0.95) else int(references)
    if extra is not None:
        n_ref = 0
    refs: list[Any] = []
    source: list[Any] = list(uv)
    if n_ref and train is not None:
        ut = [np.asarray(x, dtype=np.float64) for x in train[0]]
        yt = [np.asarray(x, dtype=np.float64) for x in train[1]]
        if progress is not None:
            progress(f"fitting {2 * n_ref} reference networks for the detector's threshold")
        refs = fit_references(predictor, ut, yt, uv, yv, n_references=n_ref, n_folds=n_ref, rng=rng)
        source = ut + uv
    rule = calibrate_tolerance_rule(
        predictor,
        u,
        y,
        false_alarm_rate=rate,
        window=window,
        segments=segments,
        references=refs,
        surrogate_from=source,
        rng=rng,
        extra=extra,
    )
    return rule, len(refs)


def calibrate_for_training(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    *,
    dt: float,
    segments: Sequence[tuple[int, int]] | None = None,
    false_alarm_rate: float = 0.01,
    window: int = DEFAULT_WINDOW,
    method: str = "tolerance",
    train: tuple[Sequence[ArrayLike], Sequence[ArrayLike]] | None = None,
    references: int = 4,
    rng: int = 0,
    progress: Callable[[str], None] | None = None,
    extra: ArrayLike | None = None,
) -> TrainingCalibration:
    """Calibrate the detector of a freshly trained predictor on held-out healthy data.

    What ``valvewatch train`` does after fitting: the held-out record is the validation
    data of the training (used to choose the number of sigmoid units, never to fit the
    weights). When it is too short for the asked rate no rule is made and ``reason``
    says why; every other problem is an error.

    Parameters
    ----------
    predictor : Predictor
        The trained model.
    u, y : array_like of shape (n_samples,)
        Held-out healthy record: normalised input and measured position.
    dt : float
        Sample time of the record, s (stored with the rule).
    segments : sequence of (start, stop), optional
        Contiguous pieces of the record.
    false_alarm_rate : float
        Wanted fraction of healthy windows called faulty (default 0.01).
    window : int
        Samples per window (default 160).
    method : {'tolerance', 'conformal'}
        ``'tolerance'`` (default): :class:`ToleranceThreshold`, whose rate holds from a
        short record; ``'conformal'``: the order statistic of sliding held-out windows
        (:func:`calibrate_one_class_rule`).
    train : (list of inputs, list of positions), optional
        The training segments; with ``method='tolerance'`` the reference networks are
        refitted on them (without them the residual process alone sets the threshold).
    references : int
        With ``method='tolerance'``: networks refitted from other random starts, and as
        many on the training data less one block (default 4, so 8 fits). None are fitted
        when the held-out record holds enough separate windows for the order statistic.
    rng : int
        Seed of the reference fits and surrogate inputs.
    progress : callable, optional
        Receives one line before the reference fits.
    extra : array_like of shape (n_samples, n_extra), optional
        The held-out record's extra measured inputs, for a multi-input predictor
        (which gets no reference fits).

    Returns
    -------
    TrainingCalibration
    """
    owner = "calibrate_for_training"
    _check_calibration_args(false_alarm_rate, None, window, None, "residual", "segment", owner)
    ok = isinstance(dt, int | float) and not isinstance(dt, bool) and math.isfinite(dt) and dt > 0
    check_param(owner, "dt", ok, "a positive number of seconds", dt)
    check_param(
        owner, "method", method in TRAINING_CALIBRATIONS, f"one of {TRAINING_CALIBRATIONS}", method
    )
    ok = isinstance(references, int) and not isinstance(references, bool) and references >= 0
    check_param(owner, "references", ok, "a non-negative integer", references)
    ua, ya = np.asarray(u, dtype=np.float64), np.asarray(y, dtype=np.float64)
    ea = None if extra is None else np.asarray(extra, dtype=np.float64)
    n = int(ua.shape[-1])
    segs = [(0, n)] if segments is None else [(int(a), int(b)) for a, b in segments]
    rate, w = float(false_alarm_rate), int(window)
    n_ref = 0
    try:
        if method == "tolerance":
            rule: ToleranceThreshold | OneClassThreshold
            rule, n_ref = _tolerance_for_training(
                predictor, ua, ya, segs, train, rate, w, references, int(rng), progress, ea
            )
            step = None
        else:
            rule = calibrate_one_class_rule(
                predictor, ua, ya, false_alarm_rate=rate, window=w, segments=segs, extra=ea
            )
            step = rule.calibration_step_
    except ParameterError as exc:
        return TrainingCalibration(None, None, str(exc), rate, w, n, method)
    config = detector_config(
        rule,
        window=w,
        restart="segment",
        calibration_step=step,
        dt=float(dt),
        calibration_samples=n,
    )
    return TrainingCalibration(rule, config, None, rate, w, n, method, n_ref)


def detector_config(
    rule: DecisionRule,
    *,
    window: int,
    restart: str = "segment",
    calibration_step: int | None = None,
    dt: float | None = None,
    calibration_samples: int | None = None,
) -> dict[str, Any]:
    """The JSON-able description of a rule and how it was calibrated, for a model file.

    Includes the predictor signature that the rule remembers, if any.

    Raises
    ------
    ParameterError
        If ``window`` is not the window the rule remembers being calibrated on.
    """
    window_bounds(0, window)  # validates
    if rule.window_ is not None and int(window) != rule.window_:
        raise ParameterError(
            f"The 'window' argument of detector_config is {window}, but the rule was "
            f"calibrated on {rule.window_}-sample windows."
        )
    d = rule.to_dict()
    d.update(rule.calibration_context())
    d.update(
        {
            "window": int(window),
            "restart": restart,
            "calibration_step": calibration_step,
            "dt": dt,
            "calibration_samples": calibration_samples,
        }
    )
    return d


def rule_from_config(
    d: dict[str, Any], *, window: int | None = None, restart: str | None = None
) -> tuple[DecisionRule, int, str]:
    """Rule, window and restart mode from :func:`detector_config` output.

    Parameters
    ----------
    d : dict
        The stored description.
    window : int, optional
        The window the caller wants; None (default) takes the calibrated one.
    restart : {'segment', 'window'}, optional
        The restart mode the caller wants; None (default) takes the calibrated one.

    Raises
    ------
    ModelFileError
        If the description is malformed.
    ParameterError
        If ``window`` differs from the calibrated window (naming 'window').
    """
    rule = rule_from_dict(d)
    try:
        window_ = int(d.get("window", DEFAULT_WINDOW))
        restart_ = str(d.get("restart", "segment"))
    except (TypeError, ValueError) as exc:
        raise ModelFileError(f"the detector description has a bad window ({exc})") from exc
    if window_ < 2 or restart_ not in RESTARTS:
        raise ModelFileError(
            f"the detector description has window {window_} and restart {restart_!r}; "
            f"expected a window >= 2 and one of {RESTARTS}"
        )
    rule.window_ = window_
    if window is not None and int(window) != window_:
        raise ParameterError(
            f"The 'window' argument is {window}, but the {rule.kind} rule was calibrated on "
            f"{window_}-sample windows and holds only for them."
        )
    if restart is not None:
        check_param(
            "rule_from_config", "restart", restart in RESTARTS, f"one of {RESTARTS}", restart
        )
        restart_ = restart
    return rule, window_, restart_


def sample_time_warning(d: dict[str, Any], dt: float) -> str | None:
    """A warning when a record's sample time differs from the one a stored rule was made at.

    Returns None when they agree (to 1e-6) or the description has no sample time.
    """
    cal_dt = d.get("dt") if isinstance(d, dict) else None
    if cal_dt and abs(float(cal_dt) - dt) > 1e-6 * max(1.0, dt):
        return (
            f"the model was calibrated at dt {float(cal_dt):g} s and the record is sampled "
            f"at {dt:g} s; predictions assume the model's sample time"
        )
    return None
