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
     "calibration_samples": m}
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._errors import ModelFileError, ParameterError
from ._base import DecisionRule
from ._detector import RESTARTS, rule_from_dict, windowed_energies
from ._energies import DEFAULT_WINDOW
from ._predictor import Predictor
from ._thresholds import OneClassThreshold, min_calibration_windows

__all__ = ["calibrate_one_class_rule", "detector_config", "rule_from_config"]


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

    Returns
    -------
    OneClassThreshold
        Calibrated; its ``calibration_step_`` is the step used.
    """
    need = min_calibration_windows(false_alarm_rate, confidence)
    if step is None:
        segs = segments if segments is not None else [(0, np.asarray(u).shape[-1])]
        room = sum(max(0, b - a - int(window)) for a, b in segs)
        step_ = max(1, min(int(window) // 16, room // (2 * need)))
    else:
        step_ = step
    energies, _ = windowed_energies(
        predictor, u, y, window=window, step=step_, segments=segments, restart=restart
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
    return rule


def detector_config(
    rule: DecisionRule,
    *,
    window: int,
    restart: str = "segment",
    calibration_step: int | None = None,
    dt: float | None = None,
    calibration_samples: int | None = None,
) -> dict[str, Any]:
    """The JSON-able description of a rule and how it was calibrated, for a model file."""
    d = rule.to_dict()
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


def rule_from_config(d: dict[str, Any]) -> tuple[DecisionRule, int, str]:
    """Rule, window and restart mode from :func:`detector_config` output."""
    rule = rule_from_dict(d)
    try:
        window = int(d.get("window", DEFAULT_WINDOW))
        restart = str(d.get("restart", "segment"))
    except (TypeError, ValueError) as exc:
        raise ModelFileError(f"the detector description has a bad window ({exc})") from exc
    if window < 2 or restart not in RESTARTS:
        raise ModelFileError(
            f"the detector description has window {window} and restart {restart!r}; "
            f"expected a window >= 2 and one of {RESTARTS}"
        )
    return rule, window, restart
