"""The DAMADICS benchmark, Step I: valvewatch's detector on all 44 scenarios.

:func:`benchmark_damadics` does what a benchmark participant did with DABLib:

1. **Healthy data.** DGen's test signals (:func:`dgen_inputs`) drive the simulated
   actuator without a fault, with DABLib's measurement noise: one hour to fit the models,
   and two more hours (fresh noise) to calibrate the decision.
2. **Two residuals.** The stem position X' is predicted from CV by the paper's recurrent
   predictor (:class:`~valvewatch.model.NarxPredictor`, free-run) plus a linear term in
   the measured pressures (:func:`pressure_features`, fitted by least squares to the
   predictor's free-run error on the training hour): DGen swings P1 by 175 kPa at 0.1 Hz,
   the flow force on the plug swings with it and the stem answers by up to 5 % of its
   stroke, which CV alone cannot predict (the term brings the healthy residual from about
   0.024 to 0.018 rms of the stroke). The flow F' is predicted from the measured X', P1',
   P2' by a static regression on the valve's flow law
   (:class:`~valvewatch.detection.FlowRegression`), and its residual is divided by the
   healthy error's spread at the predicted flow (sensor noise plus a part proportional to
   the flow), so that one threshold serves the whole stroke. Several faults change the
   flow and not the position (leakages, the bypass, sedimentation, the flow sensor), and a
   fault of the position sensor (f13) is hidden from the position residual by the
   positioner, which holds the faulty reading at the set point.
3. **The decision.** Each residual's energy over a sliding window (``window`` samples
   ending at the current one) is thresholded by a one-class rule calibrated on the healthy
   hours (:func:`~valvewatch.detection.calibrate_one_class_rule`); the rules' decision is
   high when either fires. The false-alarm rate is held overall by Bonferroni: each of the
   two rules is calibrated to half of ``false_alarm_rate``, so the rate of windows in
   which either fires is at most ``false_alarm_rate`` (the union bound). The detection
   decision DD is that decision held for ``hold`` seconds after its last firing (an alarm
   off-delay, ISA-18.2): a residual that the fault drives above the threshold only over
   part of each CV cycle (a clogged stem only near the top of its travel; the flow reading
   saturates at the top of its range when the valve is open) would otherwise give a
   decision that falls and rises every cycle, and Appendix II times the detection to the
   *last* rising edge. ``hold=0`` gives the rules'
   raw decision.
4. **The scenarios.** Each of the 44 Step I scenarios (:data:`STEP1_SCENARIOS`) is
   simulated from 0 to its horizon ``t_hor`` with DGen's inputs and its own noise, DD is
   computed on every sample, and the indices of Appendix II follow
   (:func:`detection_indices`).

The simulator integrates at DABLib's 2.5 ms and samples at 0.25 s, fed with DGen's
sines interpolated linearly between those samples (DGen drives its ``Act`` block with
continuous sines; P2's period is only pi seconds); the detector sees every fourth sample,
the 1 s record that DGen's zero-order hold outputs.

Predictor orders for 1 s data: A3 strokes in 3 to 20 s and its positioner follows CV
within a few samples, so two lagged outputs and two lagged inputs (``na = nb = 2``, delay
1) with four sigmoid units are enough: free-run fit on a healthy validation record, from CV
alone, 87 % for orders 1/1 and 2/2 with four sigmoids, 83 % for 3/3 with four; a linear 3/3
model reached 90 % on CV alone but left a larger residual once the pressure term was added
(0.019 against 0.015 rms of the stroke).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError, check_param
from ..detection import OneClassThreshold, Predictor, calibrate_one_class_rule, detect
from ..detection._flow_residual import FlowRegression, GivenPrediction
from ..model import NarxPredictor
from ..valve.damadics import ACTUATORS, ActuatorFault, get_actuator, simulate_actuator
from ._damadics_indices import DetectionIndices, TimeZones, detection_indices
from ._damadics_scenarios import STEP1_SCENARIOS, DamadicsScenario, dgen_inputs

__all__ = [
    "DEFAULT_FALSE_ALARM_RATE",
    "DEFAULT_HOLD_S",
    "DEFAULT_WINDOW_S",
    "RESIDUALS",
    "DamadicsBenchmarkResult",
    "DamadicsDetector",
    "FaultEffect",
    "ScenarioResult",
    "ScenarioTrace",
    "benchmark_damadics",
    "dgen_record",
    "fault_effect",
    "off_delay",
    "run_scenario",
    "scenario_trace",
    "train_damadics_detector",
]

logger = logging.getLogger(__name__)

#: Fraction of healthy windows in which the combined decision may fire.
DEFAULT_FALSE_ALARM_RATE = 1e-3
#: Samples (s at 1 s) of the sliding energy window.
DEFAULT_WINDOW_S = 60
#: Samples (s at 1 s) for which the decision stays high after the last firing (off-delay).
DEFAULT_HOLD_S = 120
#: The residuals of the bank: stem position and flow.
RESIDUALS: tuple[str, ...] = ("x", "flow")

_SIM_DT = 0.25  # simulator output step, s
_SAMPLE_S = 1.0  # the record's sample time, s (DGen's zero-order hold)
_TRAIN_S = 3600
#: The position predictor's orders and size (see the module docs).
_NARX_ORDERS: dict[str, Any] = {"na": 2, "nb": 2, "n_sigmoids": 4}
_CALIBRATION_S = 7200

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True, eq=False)
class DgenRecord:
    """One DGen record at 1 s: the measured signals (normalised 0..1) and the fault's strength.

    Attributes
    ----------
    time_s, cv, x, flow, p1, p2 : ndarray of shape (n_samples,)
        Time (s), controller output, and the measured X', F', P1', P2'.
    strength : ndarray of shape (n_samples,)
        Fault strength ``fs(t)`` (zeros for a healthy record).
    x_true, flow_t_per_h : ndarray of shape (n_samples,)
        The physical stem position and flow (t/h), for figures and analysis.
    """

    time_s: NDArray[np.float64]
    cv: NDArray[np.float64]
    x: NDArray[np.float64]
    flow: NDArray[np.float64]
    p1: NDArray[np.float64]
    p2: NDArray[np.float64]
    strength: NDArray[np.float64]
    x_true: NDArray[np.float64]
    flow_t_per_h: NDArray[np.float64]


def dgen_record(
    n_samples: int,
    *,
    actuator: str = "A3",
    fault: ActuatorFault | None = None,
    rng: np.random.Generator | int | None = None,
) -> DgenRecord:
    """Simulate DGen: the actuator driven by its test signals, sampled at 1 s.

    Parameters
    ----------
    n_samples : int
        Samples at 1 s (from t = 0).
    actuator : {'A1', 'A2', 'A3'}
    fault : ActuatorFault, optional
    rng : numpy.random.Generator, int or None
        Source of the measurement noise.

    Returns
    -------
    DgenRecord
    """
    per = round(_SAMPLE_S / _SIM_DT)
    t = np.arange(n_samples * per) * _SIM_DT
    cv, p1, p2, t1 = dgen_inputs(t)
    r = simulate_actuator(
        cv,
        p1,
        p2,
        t1,
        actuator=actuator,
        faults=() if fault is None else (fault,),
        dt=_SIM_DT,
        rng=rng,
        interpolation="linear",
    )
    k = slice(None, None, per)
    ts = t[k]
    strength = np.zeros(ts.size) if fault is None else fault.strength_at(ts)
    return DgenRecord(
        time_s=np.asarray(ts, dtype=np.float64),
        cv=cv[k].copy(),
        x=r.x_meas[k].copy(),
        flow=r.flow_meas[k].copy(),
        p1=r.p1_meas[k].copy(),
        p2=r.p2_meas[k].copy(),
        strength=strength,
        x_true=r.x[k].copy(),
        flow_t_per_h=r.flow_t_per_h[k].copy(),
    )


@dataclass(frozen=True)
class FaultEffect:
    """How much a scenario's fault changes the signals the detector sees (no noise).

    Differences between the faulty and the healthy actuator, both noise-free and driven
    by DGen's inputs, over ``[t_from, t_hor]``: the measured stem position X' (fraction of
    the stroke) and the measured flow F' (fraction of its transducer range), against
    DABLib's sensor noise :data:`~valvewatch.valve.damadics.NOISE_STD` (0.0014).

    Attributes
    ----------
    label : str
    dx_max, dx_rms : float
        Largest and rms change of X'.
    dflow_max, dflow_rms : float
        Largest and rms change of F'.
    """

    label: str
    dx_max: float
    dx_rms: float
    dflow_max: float
    dflow_rms: float

    def to_dict(self) -> dict[str, Any]:
        """All fields."""
        return {
            "scenario": self.label,
            "dx_max": self.dx_max,
            "dx_rms": self.dx_rms,
            "dflow_max": self.dflow_max,
            "dflow_rms": self.dflow_rms,
        }


def fault_effect(scenario: DamadicsScenario, *, actuator: str = "A3") -> FaultEffect:
    """The change a scenario's fault makes to X' and F', without noise (see FaultEffect)."""
    act = _check_actuator("fault_effect", actuator)
    per = round(_SAMPLE_S / _SIM_DT)
    t = np.arange(scenario.n_samples * per) * _SIM_DT
    cv, p1, p2, t1 = dgen_inputs(t)
    faults = [[], [scenario.actuator_fault()]]
    r = simulate_actuator(
        np.vstack([cv, cv]), p1, p2, t1, actuator=act, faults=faults, dt=_SIM_DT,
        noise=False, interpolation="linear",
    )  # fmt: skip
    k = slice(None, None, per)
    ts = t[k]
    z = (ts >= scenario.zones.t_from) & (ts <= scenario.zones.t_hor)
    dx = (r.x_meas[1, k] - r.x_meas[0, k])[z]
    df = (r.flow_meas[1, k] - r.flow_meas[0, k])[z]
    return FaultEffect(
        scenario.label,
        float(np.max(np.abs(dx))),
        float(np.sqrt(np.mean(dx * dx))),
        float(np.max(np.abs(df))),
        float(np.sqrt(np.mean(df * df))),
    )


@dataclass(frozen=True, eq=False)
class ScenarioTrace:
    """What the detector saw and decided in one scenario, sample by sample (1 s).

    Attributes
    ----------
    scenario : DamadicsScenario
    record : DgenRecord
    prediction : dict of str to ndarray
        Predicted X', and predicted F' over the healthy error's spread (keys of
        :data:`RESIDUALS`).
    score : dict of str to ndarray
        Each residual's window energy ending at each sample (NaN before the first window).
    threshold : dict of str to float
        Each rule's threshold on its energy.
    fired : dict of str to ndarray of bool
        Each rule's decision on each sample.
    decision : ndarray of bool
        The detection decision DD (either rule).
    indices : DetectionIndices
    actuator : str
        The simulated actuator.
    spread : ndarray
        The flow error's healthy standard deviation at each sample (normalised flow).
    """

    scenario: DamadicsScenario
    record: DgenRecord
    prediction: dict[str, NDArray[np.float64]]
    score: dict[str, NDArray[np.float64]]
    threshold: dict[str, float]
    fired: dict[str, NDArray[np.bool_]]
    decision: NDArray[np.bool_]
    indices: DetectionIndices
    actuator: str
    spread: NDArray[np.float64]

    def residual(self, name: str) -> NDArray[np.float64]:
        """The residual ``name``: X' - X_hat ('x'), or (F' - F_hat) / spread ('flow')."""
        meas = self.record.x if name == "x" else self.record.flow / self.spread
        return meas - self.prediction[name]


@dataclass(frozen=True, eq=False)
class DamadicsDetector:
    """The trained bank: X' from CV (NARX) and the pressures, F' from X', P1', P2', two rules.

    Attributes
    ----------
    actuator : str
    narx : NarxPredictor
        X' from CV, free-run.
    pressure_coef : ndarray of shape (5,)
        The position prediction's pressure term, on :func:`pressure_features`.
    flow : FlowRegression
    rules : dict of str to OneClassThreshold
        One rule per residual, each at ``false_alarm_rate / 2``.
    window : int
        Samples of the sliding energy window.
    false_alarm_rate : float
        The overall rate the two rules share.
    summary : dict
        Fits and thresholds, JSON-able.
    """

    actuator: str
    narx: NarxPredictor
    pressure_coef: NDArray[np.float64]
    flow: FlowRegression
    rules: dict[str, OneClassThreshold]
    window: int
    false_alarm_rate: float
    hold: int = 0
    summary: dict[str, Any] = field(default_factory=dict)

    def predict_x(self, rec: DgenRecord) -> NDArray[np.float64]:
        """Predicted X': the NARX free run from CV (started from the first measured X')
        plus the linear pressure term."""
        lag = self.narx.max_lag_
        xhat = self.narx.predict(rec.cv, y_init=rec.x[:lag])
        return xhat + pressure_features(rec.p1, rec.p2) @ self.pressure_coef

    def decide(
        self, rec: DgenRecord
    ) -> tuple[
        dict[str, NDArray[np.float64]],
        dict[str, NDArray[np.float64]],
        dict[str, NDArray[np.bool_]],
        NDArray[np.bool_],
    ]:
        """Predictions, window energies, per-rule decisions and DD on every sample."""
        n = rec.time_s.size
        fhat = self.flow.predict(rec.x, rec.p1, rec.p2)
        sd = self.flow.spread(fhat)
        pairs: dict[str, tuple[Predictor, NDArray[np.float64], NDArray[np.float64]]] = {
            "x": (GivenPrediction("position"), self.predict_x(rec), rec.x),
            "flow": (GivenPrediction("flow / spread"), fhat / sd, rec.flow / sd),
        }
        pred: dict[str, NDArray[np.float64]] = {}
        score: dict[str, NDArray[np.float64]] = {}
        fired: dict[str, NDArray[np.bool_]] = {}
        for name, (model, u, y) in pairs.items():
            res = detect(model, u, y, self.rules[name], window=self.window, step=1)
            last = res.energies.end - 1
            s = np.full(n, np.nan)
            s[last] = res.score
            f = np.zeros(n, dtype=bool)
            f[last] = res.faulty
            pred[name] = res.prediction
            score[name] = s
            fired[name] = f
        dd = off_delay(np.logical_or.reduce([fired[k] for k in RESIDUALS]), self.hold)
        return pred, score, fired, dd


def pressure_features(p1: NDArray[np.float64], p2: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(1, P1'[k], P2'[k], P1'[k-1], P2'[k-1])``, shape ``(n, 5)`` (``k - 1`` held at 0).

    The regressors of the position residual's pressure term: the flow force on the plug
    moves the stem with ``P1 - P2`` and the positioner corrects it within a sample or two.
    """
    a1 = np.concatenate(([p1[0]], p1[:-1]))
    a2 = np.concatenate(([p2[0]], p2[:-1]))
    return np.column_stack([np.ones_like(p1), p1, p2, a1, a2])


def off_delay(fired: NDArray[np.bool_], hold: int) -> NDArray[np.bool_]:
    """The decision held high for ``hold`` samples after the last firing (an alarm off-delay).

    ``out[k] = any(fired[k - hold .. k])``; ``hold = 0`` returns ``fired`` unchanged.

    Examples
    --------
    >>> off_delay(np.array([0, 1, 0, 0, 0, 1, 0], dtype=bool), 2).astype(int).tolist()
    [0, 1, 1, 1, 0, 1, 1]
    """
    f = np.asarray(fired, dtype=bool)
    if hold <= 0:
        return f.copy()
    c = np.concatenate(([0], np.cumsum(f, dtype=np.int64)))
    k = np.arange(f.size)
    lo = np.maximum(k - hold, 0)
    return (c[k + 1] - c[lo]) > 0


def _check_rate(owner: str, rate: object) -> float:
    if isinstance(rate, int | float) and not isinstance(rate, bool) and 0 < rate < 0.5:
        return float(rate)
    check_param(owner, "false_alarm_rate", False, "a fraction in (0, 0.5)", rate)
    raise AssertionError  # unreachable: check_param raised


def _int_in(owner: str, name: str, v: object, lo: int, hi: int, what: str) -> int:
    if isinstance(v, int | np.integer) and not isinstance(v, bool) and lo <= v <= hi:
        return int(v)
    check_param(owner, name, False, f"an integer {lo}..{hi} ({what})", v)
    raise AssertionError  # unreachable: check_param raised


def _check_window(owner: str, window: object) -> int:
    return _int_in(owner, "window", window, 2, 600, "samples at 1 s")


def _check_hold(owner: str, hold: object) -> int:
    return _int_in(owner, "hold", hold, 0, 3600, "samples at 1 s")


def _check_actuator(owner: str, actuator: object) -> str:
    names = tuple(ACTUATORS)
    ok = isinstance(actuator, str) and actuator.upper() in names
    check_param(owner, "actuator", ok, f"one of {', '.join(names)}", actuator)
    return str(actuator).upper()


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
    act = _check_actuator(owner, actuator)
    rate = _check_rate(owner, false_alarm_rate)
    w = _check_window(owner, window)
    h = _check_hold(owner, hold)
    ss = rng if isinstance(rng, np.random.SeedSequence) else np.random.SeedSequence(rng)
    s_train, s_cal, s_narx = ss.spawn(3)
    t0 = time.perf_counter()
    train = dgen_record(_TRAIN_S, actuator=act, rng=np.random.default_rng(s_train))
    cal = dgen_record(_CALIBRATION_S, actuator=act, rng=np.random.default_rng(s_cal))
    t_sim = time.perf_counter() - t0
    _check_in_range(act, train)
    narx = NarxPredictor(
        **_NARX_ORDERS, n_starts=2, analysis=False, rng=np.random.default_rng(s_narx)
    ).fit(train.cv, train.x)
    lag = narx.max_lag_
    x_free = train.x - narx.predict(train.cv, y_init=train.x[:lag])
    pcoef, *_ = np.linalg.lstsq(
        pressure_features(train.p1, train.p2)[lag:], x_free[lag:], rcond=None
    )
    flow = FlowRegression().fit(train.x, train.p1, train.p2, train.flow)
    each = rate / len(RESIDUALS)
    fcal = flow.predict(cal.x, cal.p1, cal.p2)
    sdcal = flow.spread(fcal)
    det0 = DamadicsDetector(act, narx, np.ascontiguousarray(pcoef), flow, {}, w, rate, h)
    xcal = det0.predict_x(cal)
    rules = {
        "x": calibrate_one_class_rule(
            GivenPrediction("position"), xcal, cal.x, false_alarm_rate=each, window=w, step=1
        ),
        "flow": calibrate_one_class_rule(
            GivenPrediction("flow / spread"),
            fcal / sdcal,
            cal.flow / sdcal,
            false_alarm_rate=each,
            window=w,
            step=1,
        ),
    }
    x_res = cal.x - xcal
    x_narx = cal.x - narx.predict(cal.cv, y_init=cal.x[:lag])
    f_res = (cal.flow - fcal) / sdcal
    assert narx.fit_result_ is not None  # set by fit
    summary: dict[str, Any] = {
        "training_s": _TRAIN_S,
        "calibration_s": _CALIBRATION_S,
        "narx": {
            "na": narx.orders_.na,
            "nb": narx.orders_.nb,
            "nk": narx.orders_.nk,
            "n_sigmoids": narx.n_sigmoids_,
            "validation_nrmse": narx.fit_result_.validation_nrmse,
        },
        "flow_regression": flow.to_dict(),
        "residual_rms": {
            "x": float(np.sqrt(np.mean(x_res[lag:] ** 2))),
            "x_without_pressure_term": float(np.sqrt(np.mean(x_narx[lag:] ** 2))),
            "flow": float(np.sqrt(np.mean(f_res**2))),
        },
        "thresholds": {k: float(r.threshold_) for k, r in rules.items()},
        "false_alarm_rate_each": each,
        "combination": "Bonferroni: DD = x rule or flow rule, each at false_alarm_rate / 2",
        "seconds": {"simulate": t_sim, "total": time.perf_counter() - t0},
    }
    logger.info(
        "DAMADICS detector for %s: residual rms x %.4f, flow %.4f; thresholds %s",
        act,
        summary["residual_rms"]["x"],
        summary["residual_rms"]["flow"],
        summary["thresholds"],
    )
    summary["hold_s"] = h
    summary["pressure_coef"] = [float(c) for c in pcoef]
    return DamadicsDetector(
        act, narx, np.ascontiguousarray(pcoef), flow, rules, w, rate, h, summary
    )


def run_scenario(
    detector: DamadicsDetector,
    scenario: DamadicsScenario,
    *,
    rng: np.random.Generator | int | None = None,
) -> ScenarioTrace:
    """Simulate one Step I scenario on the detector's actuator and decide on every sample.

    Parameters
    ----------
    detector : DamadicsDetector
    scenario : DamadicsScenario
    rng : numpy.random.Generator, int or None
        Source of the scenario's measurement noise.

    Returns
    -------
    ScenarioTrace
    """
    rec = dgen_record(
        scenario.n_samples,
        actuator=detector.actuator,
        fault=scenario.actuator_fault(),
        rng=rng,
    )
    pred, score, fired, dd = detector.decide(rec)
    idx = detection_indices(dd, rec.time_s, scenario.zones, rec.strength)
    thr = {k: float(r.threshold_) for k, r in detector.rules.items()}
    sd = detector.flow.spread(detector.flow.predict(rec.x, rec.p1, rec.p2))
    return ScenarioTrace(scenario, rec, pred, score, thr, fired, dd, idx, detector.actuator, sd)


@dataclass(frozen=True)
class ScenarioResult:
    """The indices of one scenario and which residuals fired.

    Attributes
    ----------
    scenario : DamadicsScenario
    indices : DetectionIndices
    fired : tuple of str
        The residuals whose rule was high at some sample in ``[t_from, t_hor]``.
    seconds : float
        Wall time of the scenario (simulation and detection), s.
    """

    scenario: DamadicsScenario
    indices: DetectionIndices
    fired: tuple[str, ...]
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """One row of the issue's JSON table."""
        s = self.scenario
        d: dict[str, Any] = {"fault": s.fault, "mode": s.mode, "strength": s.strength}
        d.update(self.indices.to_dict())
        d.update(
            {
                "t_fd": s.t_fd,
                "t_hor": self.indices.zones.t_hor,
                "residuals_fired": list(self.fired),
            }
        )
        return d


@dataclass(frozen=True)
class DamadicsBenchmarkResult:
    """The 44 scenarios' indices for one actuator and seed.

    Attributes
    ----------
    actuator : str
    seed : int
    false_alarm_rate : float
    window : int
        Samples of the energy window.
    hold : int
        Off-delay of the decision, samples.
    rows : tuple of ScenarioResult
    detector : dict
        The detector's summary (fits, thresholds, combination rule).
    seconds : float
        Wall time of the whole run, s.
    """

    actuator: str
    seed: int
    false_alarm_rate: float
    window: int
    hold: int
    rows: tuple[ScenarioResult, ...]
    detector: dict[str, Any]
    seconds: float

    def counts(self) -> dict[str, int]:
        """Scenarios run, detected, and with ``r_fd == 0``."""
        return {
            "scenarios": len(self.rows),
            "detected": sum(r.indices.detected for r in self.rows),
            "r_fd_zero": sum(r.indices.r_fd == 0 for r in self.rows),
        }

    def to_dict(self) -> dict[str, Any]:
        """``{"scenarios": [...], "actuator", "seed", ...}`` (times in s)."""
        return {
            "scenarios": [r.to_dict() for r in self.rows],
            "actuator": self.actuator,
            "seed": self.seed,
            "false_alarm_rate": self.false_alarm_rate,
            "window_s": self.window,
            "hold_s": self.hold,
            "sample_time_s": _SAMPLE_S,
            "zones": {"t_on": TimeZones().t_on, "t_from": TimeZones().t_from, "t_ov": 600.0},
            "summary": self.counts(),
            "detector": self.detector,
            "seconds": self.seconds,
        }


def benchmark_damadics(
    actuator: str = "A3",
    seed: int = 0,
    false_alarm_rate: float = DEFAULT_FALSE_ALARM_RATE,
    progress: Progress | None = None,
    *,
    window: int = DEFAULT_WINDOW_S,
    hold: int = DEFAULT_HOLD_S,
    scenarios: Sequence[DamadicsScenario] | None = None,
) -> DamadicsBenchmarkResult:
    """Run valvewatch's detector on the DAMADICS Step I scenarios of one actuator.

    Parameters
    ----------
    actuator : {'A1', 'A2', 'A3'}
        The Lublin actuator simulated (DABLib's DGen is A3).
    seed : int
        Seeds everything: the healthy records, the predictor's initialisation and each
        scenario's noise (one independent stream each, from ``numpy.random.SeedSequence``).
    false_alarm_rate : float
        Overall fraction of healthy windows in which the decision may fire.
    progress : callable, optional
        Called as ``progress(i, n, label)`` before scenario ``i`` of ``n`` (0-based) and
        once more with ``i == n`` at the end.
    window : int
        Samples of the sliding energy window (1 s each).
    hold : int
        Off-delay of the decision, samples: DD stays high this long after the last
        firing of either rule (0: the rules' raw decision).
    scenarios : sequence of DamadicsScenario, optional
        A subset to run (default: all 44).

    Returns
    -------
    DamadicsBenchmarkResult
    """
    owner = "benchmark_damadics"
    act = _check_actuator(owner, actuator)
    seed_ = _int_in(owner, "seed", seed, 0, 2**63 - 1, "a seed")
    rate = _check_rate(owner, false_alarm_rate)
    w = _check_window(owner, window)
    h = _check_hold(owner, hold)
    todo = tuple(STEP1_SCENARIOS if scenarios is None else scenarios)
    if not todo or not all(isinstance(s, DamadicsScenario) for s in todo):
        raise ParameterError(
            f"The 'scenarios' argument of {owner} must be a non-empty sequence of "
            "DamadicsScenario (see STEP1_SCENARIOS)."
        )
    get_actuator(act)
    t0 = time.perf_counter()
    s_det, s_scen = np.random.SeedSequence(seed_).spawn(2)
    if progress is not None:
        progress(0, len(todo), "training")
    det = train_damadics_detector(act, false_alarm_rate=rate, window=w, hold=h, rng=s_det)
    # one noise stream per Step I scenario, fixed by its place in STEP1_SCENARIOS
    streams = s_scen.spawn(len(STEP1_SCENARIOS))
    rows = []
    for i, sc in enumerate(todo):
        if progress is not None:
            progress(i, len(todo), sc.label)
        t1 = time.perf_counter()
        k = STEP1_SCENARIOS.index(sc) if sc in STEP1_SCENARIOS else i % len(streams)
        tr = run_scenario(det, sc, rng=np.random.default_rng(streams[k]))
        zone = (tr.record.time_s >= sc.zones.t_from) & (tr.record.time_s <= sc.zones.t_hor)
        fired = tuple(name for name in RESIDUALS if bool(np.any(tr.fired[name][zone])))
        rows.append(ScenarioResult(sc, tr.indices, fired, time.perf_counter() - t1))
    if progress is not None:
        progress(len(todo), len(todo), "done")
    return DamadicsBenchmarkResult(
        act, seed_, rate, w, h, tuple(rows), det.summary, time.perf_counter() - t0
    )


def scenario_trace(
    label: str,
    *,
    actuator: str = "A3",
    seed: int = 0,
    false_alarm_rate: float = DEFAULT_FALSE_ALARM_RATE,
    window: int = DEFAULT_WINDOW_S,
    hold: int = DEFAULT_HOLD_S,
) -> ScenarioTrace:
    """The trace of one scenario as :func:`benchmark_damadics` runs it (same seeds).

    Parameters
    ----------
    label : str
        The scenario, e.g. ``'f16-abrupt-0.5'`` (see :func:`find_scenario`).
    actuator, seed, false_alarm_rate, window, hold
        As for :func:`benchmark_damadics`.
    """
    from ._damadics_scenarios import find_scenario

    owner = "scenario_trace"
    sc = find_scenario(label)
    act = _check_actuator(owner, actuator)
    rate = _check_rate(owner, false_alarm_rate)
    w = _check_window(owner, window)
    h = _check_hold(owner, hold)
    seed_ = _int_in(owner, "seed", seed, 0, 2**63 - 1, "a seed")
    s_det, s_scen = np.random.SeedSequence(seed_).spawn(2)
    det = train_damadics_detector(act, false_alarm_rate=rate, window=w, hold=h, rng=s_det)
    streams = s_scen.spawn(len(STEP1_SCENARIOS))
    k = STEP1_SCENARIOS.index(sc)
    return run_scenario(det, sc, rng=np.random.default_rng(streams[k]))
