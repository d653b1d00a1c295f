"""Training and calibration of the DAMADICS detector on healthy DGen data.

One simulated hour fits the position predictor (NARX from CV and P1', P2', plus the
pressure term fitted by least squares to its free-run error) and the flow regression;
two more hours,
with fresh noise, calibrate the two one-class rules, each at half the overall false-alarm
rate (Bonferroni). See :mod:`valvewatch.evaluation.damadics._benchmark` for the method
and the predictor's orders.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..._errors import ParameterError
from ...detection import (
    FlowRegression,
    GivenPrediction,
    OneClassThreshold,
    calibrate_one_class_rule,
)
from ...model import NarxPredictor
from ._checks import check_actuator, check_hold, check_rate, check_window
from ._detector import (
    DEFAULT_FALSE_ALARM_RATE,
    DEFAULT_HOLD_S,
    DEFAULT_WINDOW_S,
    RESIDUALS,
    DamadicsDetector,
    position_inputs,
    pressure_features,
)
from ._record import DgenRecord, dgen_record

__all__ = ["CALIBRATION_RECORDS", "CALIBRATION_S", "TRAIN_S", "train_damadics_detector"]

logger = logging.getLogger(__name__)

#: Samples (s at 1 s) of the healthy record the models are fitted to.
TRAIN_S = 3600
#: Samples (s at 1 s) of each healthy record the rules are calibrated on.
CALIBRATION_S = 7200
#: Healthy records (each with its own noise) the rules are calibrated on.
CALIBRATION_RECORDS = 4
#: The position predictor's orders and size (see the benchmark's module docs): X' from CV
#: and the measured pressures P1', P2' (extra inputs, two lags each, no delay).
_NARX_ORDERS: dict[str, Any] = {"na": 2, "nb": 2, "nk": 0, "n_sigmoids": 4, "extra_nb": 2}


def _check_in_range(actuator: str, rec: DgenRecord) -> None:
    """Refuse an actuator on which DGen's signals leave the transducers' ranges."""
    top = {
        "P1'": float(np.mean(rec.p1 >= 0.99)),
        "P2'": float(np.mean(rec.p2 >= 0.99)),
        "F'": float(np.mean(rec.flow >= 0.97)),
    }
    bad = {k: v for k, v in top.items() if v > 0.9}
    if bad:
        what = ", ".join(f"{k} in {100 * v:.0f} %" for k, v in bad.items())
        raise ParameterError(
            f"The 'actuator' {actuator} cannot run DABLib's Step I: DGen's test signals "
            f"(P1 3.5 MPa, P2 2.6 MPa, made for A3) put the readings at the top of its "
            f"transducers' ranges ({what} of the samples).",
            params=("actuator",),
        )


def _fit_position(
    train: DgenRecord, seed: np.random.SeedSequence
) -> tuple[NarxPredictor, NDArray[np.float64]]:
    """The NARX predictor of X' from CV, P1', P2' and the pressure term on its free-run error."""
    narx = NarxPredictor(
        **_NARX_ORDERS, n_starts=2, analysis=False, rng=np.random.default_rng(seed)
    ).fit(train.cv, train.x, extra=position_inputs(train))
    lag = narx.max_lag_
    x_free = train.x - narx.predict(train.cv, y_init=train.x[:lag], extra=position_inputs(train))
    pcoef, *_ = np.linalg.lstsq(
        pressure_features(train.p1, train.p2)[lag:], x_free[lag:], rcond=None
    )
    return narx, np.ascontiguousarray(pcoef)


def _calibrate(
    det: DamadicsDetector, cals: list[DgenRecord], each: float
) -> tuple[dict[str, OneClassThreshold], dict[str, float]]:
    """The two rules, each at ``each``, and the healthy residuals' rms on ``cals``.

    ``det`` is the detector without its rules (its predictors, window and hold). Each
    calibration record is its own segment: the position predictor runs free from the
    start of each, and no window spans two.
    """
    w = det.window
    lag = det.narx.max_lag_
    xs, xh, xn, fs, fh = [], [], [], [], []
    for cal in cals:
        fcal = det.flow.predict(cal.x, cal.p1, cal.p2)
        sdcal = det.flow.spread(fcal)
        xs.append(cal.x)
        xh.append(det.predict_x(cal))
        xn.append(det.narx.predict(cal.cv, y_init=cal.x[:lag], extra=position_inputs(cal)))
        fs.append(cal.flow / sdcal)
        fh.append(fcal / sdcal)
    ends = np.cumsum([c.x.size for c in cals])
    segments = [(int(e - c.x.size), int(e)) for e, c in zip(ends, cals, strict=True)]
    x, xhat, xnarx, f, fhat = (np.concatenate(v) for v in (xs, xh, xn, fs, fh))
    rules = {
        "x": calibrate_one_class_rule(
            GivenPrediction("position"),
            xhat,
            x,
            false_alarm_rate=each,
            window=w,
            step=1,
            segments=segments,
        ),
        "flow": calibrate_one_class_rule(
            GivenPrediction("flow / spread"),
            fhat,
            f,
            false_alarm_rate=each,
            window=w,
            step=1,
            segments=segments,
        ),
    }
    keep = np.ones(x.size, dtype=bool)
    for a, _ in segments:
        keep[a : a + lag] = False
    rms = {
        "x": float(np.sqrt(np.mean((x - xhat)[keep] ** 2))),
        "x_without_pressure_term": float(np.sqrt(np.mean((x - xnarx)[keep] ** 2))),
        "flow": float(np.sqrt(np.mean((f - fhat) ** 2))),
    }
    return rules, rms


def _summary(
    narx: NarxPredictor,
    flow: FlowRegression,
    rules: dict[str, OneClassThreshold],
    residual_rms: dict[str, float],
    each: float,
    seconds: dict[str, float],
) -> dict[str, Any]:
    """The detector's fits and thresholds, JSON-able."""
    assert narx.fit_result_ is not None  # set by fit
    return {
        "training_s": TRAIN_S,
        "calibration_s": CALIBRATION_S,
        "calibration_records": CALIBRATION_RECORDS,
        "narx": {
            "na": narx.orders_.na,
            "nb": narx.orders_.nb,
            "nk": narx.orders_.nk,
            "n_sigmoids": narx.n_sigmoids_,
            "extra_inputs": ["P1'", "P2'"],
            "extra_lags": [[int(b), int(k)] for b, k in narx.orders_.extra],
            "validation_nrmse": narx.fit_result_.validation_nrmse,
        },
        "flow_regression": flow.to_dict(),
        "residual_rms": residual_rms,
        "thresholds": {k: float(r.threshold_) for k, r in rules.items()},
        "false_alarm_rate_each": each,
        "combination": "Bonferroni: DD = x rule or flow rule, each at false_alarm_rate / 2",
        "seconds": seconds,
    }


def train_damadics_detector(
    actuator: str = "A3",
    *,
    false_alarm_rate: float = DEFAULT_FALSE_ALARM_RATE,
    window: int = DEFAULT_WINDOW_S,
    hold: int = DEFAULT_HOLD_S,
    rng: np.random.SeedSequence | int | None = 0,
) -> DamadicsDetector:
    """Train and calibrate the two-residual detector on healthy DGen data of one actuator.

    Parameters
    ----------
    actuator : {'A1', 'A2', 'A3'}
    false_alarm_rate : float
        Fraction of healthy windows in which the combined decision may fire; each of the
        two rules gets half of it (Bonferroni).
    window : int
        Samples of the sliding energy window (1 s each).
    hold : int
        Off-delay of the decision, samples (see :func:`off_delay`; 0: none).
    rng : numpy.random.SeedSequence, int or None
        Seeds the noise of the two healthy records and the predictor's initialisation.

    Returns
    -------
    DamadicsDetector
    """
    owner = "train_damadics_detector"
    act = check_actuator(owner, actuator)
    rate = check_rate(owner, false_alarm_rate)
    w = check_window(owner, window)
    h = check_hold(owner, hold)
    ss = rng if isinstance(rng, np.random.SeedSequence) else np.random.SeedSequence(rng)
    s_train, s_cal, s_narx = ss.spawn(3)
    t0 = time.perf_counter()
    train = dgen_record(TRAIN_S, actuator=act, rng=np.random.default_rng(s_train))
    cals = [
        dgen_record(CALIBRATION_S, actuator=act, rng=np.random.default_rng(s))
        for s in s_cal.spawn(CALIBRATION_RECORDS)
    ]
    t_sim = time.perf_counter() - t0
    _check_in_range(act, train)
    narx, pcoef = _fit_position(train, s_narx)
    flow = FlowRegression().fit(train.x, train.p1, train.p2, train.flow)
    each = rate / len(RESIDUALS)
    unruled = DamadicsDetector(act, narx, pcoef, flow, {}, w, rate, h)
    rules, rms = _calibrate(unruled, cals, each)
    seconds = {"simulate": t_sim, "total": time.perf_counter() - t0}
    summary = _summary(narx, flow, rules, rms, each, seconds)
    logger.info(
        "DAMADICS detector for %s: residual rms x %.4f, flow %.4f; thresholds %s",
        act,
        rms["x"],
        rms["flow"],
        summary["thresholds"],
    )
    summary["hold_s"] = h
    summary["pressure_coef"] = [float(c) for c in pcoef]
    return DamadicsDetector(act, narx, pcoef, flow, rules, w, rate, h, summary)
