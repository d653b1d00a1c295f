"""The paper's experiments on its simulated valve, and the extensions of issue 4.

* :func:`train_paper_predictor`: the predictor trained on healthy band-limited data of the
  paper's valve (Ts 2 s, Tc 1 s, F 5 %, dt 0.1 s, measurement noise std 0.002).
* :func:`table1`: the paper's Table 1 protocol. For each fault (friction 5 % -> 10 %,
  -5 kPa and -8 kPa input offsets) ``trials`` scored trials, half normal, half faulty, each a
  160-sample band-limited random record. The paper's sigmoid classifier and the common
  threshold are trained per fault on *separate* labelled trials; the one-class rule is
  calibrated on separate healthy trials only. Success rate = correct verdicts / trials.
* :func:`small_faults`: smaller faults (friction 5 % -> 6 %, -1 kPa, -2 kPa) with the
  one-class rule at 1 % false alarms: detection rates, and the false-alarm rate on fresh
  healthy windows.
* :func:`fig3_data`, :func:`fig5_data`: the data behind the paper's Figs. 3 and 5.

Every function takes one ``seed`` and derives independent streams from it (training data,
calibration, each fault), so results are reproducible and recorded.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ..detection import (
    CommonThreshold,
    OneClassThreshold,
    Predictor,
    SigmoidClassifier,
    WindowEnergies,
    free_run,
)
from ..excitation import band_limited_uniform
from ..valve import FaultSpec, ValveParams, simulate
from ._metrics import Rate, RocCurve, rate, roc_curve
from ._trials import DEFAULT_NOISE_STD, PAPER_VALVE, simulate_trials, trial_energies

__all__ = [
    "PAPER_FAULTS",
    "PAPER_SUCCESS",
    "SMALL_FAULTS",
    "TAG_DEMO",
    "Fig3Data",
    "Fig5Data",
    "PaperSetup",
    "SmallFaultRow",
    "SmallFaultsResult",
    "Table1Result",
    "Table1Row",
    "calibrate_one_class",
    "fault_label",
    "fig3_data",
    "fig5_data",
    "small_faults",
    "streams",
    "table1",
    "train_paper_predictor",
]

logger = logging.getLogger(__name__)

PAPER_FAULTS: tuple[FaultSpec, ...] = (
    FaultSpec("friction", 0.10),
    FaultSpec("pressure_offset", -5.0),
    FaultSpec("pressure_offset", -8.0),
)
PAPER_SUCCESS: tuple[float, ...] = (1.00, 0.99, 1.00)
SMALL_FAULTS: tuple[FaultSpec, ...] = (
    FaultSpec("friction", 0.06),
    FaultSpec("pressure_offset", -1.0),
    FaultSpec("pressure_offset", -2.0),
)

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    return None


def fault_label(fault: FaultSpec, params: ValveParams = PAPER_VALVE) -> str:
    """``fault.describe(params)``: e.g. ``'friction 5 % -> 10 %'``, ``'-5 kPa input offset'``."""
    return fault.describe(params)


@dataclass(frozen=True)
class PaperSetup:
    """The simulated plant of the paper's section 5 and how the predictor is trained.

    Parameters
    ----------
    params : ValveParams
        The healthy valve (Ts 2 s, Tc 1 s, F 5 %, 20..100 kPa).
    dt : float
        Sample time, s (0.1).
    noise_std : float
        Measurement noise on the position, fraction of stroke (0.002).
    train_samples, validation_samples : int
        Lengths of the healthy training and validation records (3000 each).
    window : int
        Samples per trial / energy window (160).
    warmup : int
        Samples of operation before each trial, dropped (see
        :func:`valvewatch.evaluation.simulate_trials`); 0 starts the stem at its first demand.
    n_sigmoids : int or 'auto'
        Sigmoid units of the predictor ('auto': chosen by cross-validation).
    """

    params: ValveParams = field(default_factory=ValveParams)
    dt: float = 0.1
    noise_std: float = DEFAULT_NOISE_STD
    train_samples: int = 3000
    validation_samples: int = 3000
    window: int = 160
    warmup: int = 50
    n_sigmoids: int | Literal["auto"] = "auto"

    def describe(self) -> dict[str, Any]:
        d = asdict(self)
        d["params"] = asdict(self.params)
        return d


# Each use of a seed draws from its own family of streams, so that, for one seed, the
# predictor's training data, the trials of each experiment and the figures' signals are
# independent of one another (never the same random numbers twice).
TAG_TRAINING, TAG_TABLE1, TAG_SMALL_FAULTS, TAG_FIG3, TAG_FIG5, TAG_DEMO = range(1, 7)


def streams(seed: int, n: int, tag: int) -> list[np.random.Generator]:
    """``n`` independent generators for ``seed`` and purpose ``tag`` (see the TAG_ names)."""
    root = np.random.SeedSequence(seed, spawn_key=(tag,))
    return [np.random.default_rng(s) for s in root.spawn(n)]


def _check_seed(seed: object) -> int:
    if not (isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0):
        raise ParameterError(f"The 'seed' parameter must be an integer >= 0. Got {seed!r}.")
    return int(seed)


def train_paper_predictor(
    setup: PaperSetup = PaperSetup(), seed: int = 0, progress: Progress = _quiet
) -> tuple[Predictor, dict[str, Any]]:
    """Train the paper's predictor on healthy band-limited data of the paper's valve.

    Returns
    -------
    predictor : NarxPredictor
        The trained network.
    info : dict
        Seed, data sizes, training time and the validation NRMSE (free run).
    """
    from ..model import NarxPredictor  # the model layer is optional for the rest

    seed = _check_seed(seed)
    g_train, g_val, g_fit = streams(seed, 3, TAG_TRAINING)
    p = setup.params
    u = band_limited_uniform(setup.train_samples, rng=g_train)
    y = simulate(u, p, dt=setup.dt, noise_std=setup.noise_std, rng=g_train)
    uv = band_limited_uniform(setup.validation_samples, rng=g_val)
    yv = simulate(uv, p, dt=setup.dt, noise_std=setup.noise_std, rng=g_val)
    progress(
        f"training the predictor on {setup.train_samples} healthy samples "
        f"(validation {setup.validation_samples}, seed {seed})"
    )
    t0 = time.perf_counter()
    model = NarxPredictor(na=1, nb=1, n_sigmoids=setup.n_sigmoids, rng=g_fit).fit(
        u, y, u_val=uv, y_val=yv
    )
    elapsed = time.perf_counter() - t0
    yhat = free_run(model, uv, yv)
    nrmse = float(np.sqrt(np.mean((yv - yhat) ** 2)) / np.std(yv))
    info = {
        "seed": seed,
        "train_samples": setup.train_samples,
        "validation_samples": setup.validation_samples,
        "n_sigmoids": getattr(model, "n_sigmoids_", setup.n_sigmoids),
        "train_time_s": elapsed,
        "validation_nrmse": nrmse,
    }
    progress(f"  trained in {elapsed:.1f} s; validation free-run NRMSE {nrmse:.4f}")
    return model, info


# --------------------------------------------------------------------------- Table 1


@dataclass(frozen=True)
class Table1Row:
    """One fault of Table 1: success rates of the three rules on the same scored trials."""

    fault: FaultSpec
    label: str
    trials: int
    classifier: Rate
    one_class: Rate
    threshold: Rate
    paper: float
    one_class_detection: Rate
    one_class_false_alarm: Rate

    def to_dict(self) -> dict[str, Any]:
        return {
            "fault": self.label,
            "fault_kind": self.fault.kind,
            "fault_value": self.fault.value,
            "trials": self.trials,
            "success_rate": self.classifier.value,
            "success_rate_interval": [self.classifier.low, self.classifier.high],
            "one_class_success_rate": self.one_class.value,
            "one_class_success_rate_interval": [self.one_class.low, self.one_class.high],
            "threshold_success_rate": self.threshold.value,
            "threshold_success_rate_interval": [self.threshold.low, self.threshold.high],
            "paper_success_rate": self.paper,
            "one_class_detection_rate": self.one_class_detection.value,
            "one_class_false_alarm_rate": self.one_class_false_alarm.value,
        }


@dataclass(frozen=True, eq=False)
class Table1Result:
    """The reproduced Table 1 and everything needed to trust it."""

    rows: tuple[Table1Row, ...]
    seed: int
    setup: PaperSetup
    train_trials: int
    one_class: dict[str, Any]
    predictor: dict[str, Any]
    roc: dict[str, RocCurve]
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "rows": [r.to_dict() for r in self.rows],
            "seed": self.seed,
            "success_rate_is": "correct verdicts / trials, half normal and half faulty; "
            "success_rate is the paper's sigmoid classifier",
            "interval": "95 % Wilson",
            "classifier_training_trials_per_fault": self.train_trials,
            "one_class_rule": self.one_class,
            "setup": self.setup.describe(),
            "predictor": self.predictor,
            "roc_auc_one_class": {k: v.auc for k, v in self.roc.items()},
            "elapsed_s": self.elapsed_s,
        }


def _check_trials(trials: object, name: str = "trials") -> int:
    ok = isinstance(trials, int | np.integer) and not isinstance(trials, bool) and trials >= 2
    if not ok or int(trials) % 2:  # type: ignore[call-overload]
        raise ParameterError(
            f"The '{name}' parameter must be an even integer >= 2 (half normal, half faulty). "
            f"Got {trials!r}."
        )
    return int(trials)  # type: ignore[call-overload]


def calibrate_one_class(
    predictor: Predictor,
    setup: PaperSetup,
    n_windows: int,
    false_alarm_rate: float,
    rng: np.random.Generator,
    *,
    statistic: str = "residual",
    confidence: float | None = None,
) -> OneClassThreshold:
    """Calibrate the one-class rule on ``n_windows`` fresh healthy trials."""
    healthy = simulate_trials(
        n_windows,
        0,
        None,
        params=setup.params,
        n_samples=setup.window,
        dt=setup.dt,
        noise_std=setup.noise_std,
        warmup=setup.warmup,
        rng=rng,
    )
    rule = OneClassThreshold(false_alarm_rate, statistic=statistic, confidence=confidence)
    return rule.fit(trial_energies(predictor, healthy))


def table1(
    predictor: Predictor,
    *,
    setup: PaperSetup = PaperSetup(),
    faults: Sequence[FaultSpec] = PAPER_FAULTS,
    trials: int = 100,
    train_trials: int = 200,
    calibration_windows: int = 5000,
    false_alarm_rate: float = 0.001,
    statistic: str = "residual",
    seed: int = 0,
    predictor_info: dict[str, Any] | None = None,
    progress: Progress = _quiet,
) -> Table1Result:
    """The paper's Table 1 protocol with a given (trained) predictor.

    Parameters
    ----------
    predictor : Predictor
        Model of the healthy valve, e.g. from :func:`train_paper_predictor`.
    setup : PaperSetup
        The simulated plant.
    faults : sequence of FaultSpec
        Faults, one row each (default the paper's three).
    trials : int
        Scored trials per fault, half normal, half faulty (paper: 100).
    train_trials : int
        Labelled trials per fault (half faulty) on which the classifier and the common
        threshold are trained; never scored.
    calibration_windows : int
        Healthy trials on which the one-class rule is calibrated (shared by all faults).
    false_alarm_rate : float
        Rate the one-class rule is calibrated to. Default 0.1 %: the paper's faults are
        large, and at 1 % false alarms the success rate on a balanced set could not exceed
        about 99.5 %.
    statistic : str
        Statistic of the one-class rule ('residual' or 'normalised').
    seed : int
        Seed of all the trials (recorded).
    predictor_info : dict, optional
        Description of the predictor to record with the result.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    Table1Result
    """
    seed = _check_seed(seed)
    trials = _check_trials(trials)
    train_trials = _check_trials(train_trials, "train_trials")
    t0 = time.perf_counter()
    gens = streams(seed, 1 + 2 * len(faults), TAG_TABLE1)
    kw = {
        "params": setup.params,
        "n_samples": setup.window,
        "dt": setup.dt,
        "noise_std": setup.noise_std,
        "warmup": setup.warmup,
    }
    progress(f"calibrating the one-class rule on {calibration_windows} healthy trials")
    oc = calibrate_one_class(
        predictor, setup, calibration_windows, false_alarm_rate, gens[0], statistic=statistic
    )
    rows = []
    rocs: dict[str, RocCurve] = {}
    for i, (fault, paper) in enumerate(zip(faults, _paper_numbers(faults), strict=True)):
        label = fault_label(fault, setup.params)
        progress(f"{label}: {train_trials} training trials, {trials} scored trials")
        half = train_trials // 2
        tr = simulate_trials(half, half, fault, rng=gens[1 + 2 * i], **kw)  # type: ignore[arg-type]
        e_tr = trial_energies(predictor, tr)
        clf = SigmoidClassifier(rng=seed).fit(e_tr, tr.faulty)
        thr = CommonThreshold().fit(e_tr, tr.faulty)
        half = trials // 2
        sc = simulate_trials(half, half, fault, rng=gens[2 + 2 * i], **kw)  # type: ignore[arg-type]
        e_sc = trial_energies(predictor, sc)
        truth = sc.faulty
        oc_verdict = oc.predict(e_sc)
        s = oc.score(e_sc)
        rocs[label] = roc_curve(s[~truth], s[truth])
        rows.append(
            Table1Row(
                fault=fault,
                label=label,
                trials=trials,
                classifier=rate(clf.predict(e_sc) == truth),
                one_class=rate(oc_verdict == truth),
                threshold=rate(thr.predict(e_sc) == truth),
                paper=paper,
                one_class_detection=rate(oc_verdict[truth]),
                one_class_false_alarm=rate(oc_verdict[~truth]),
            )
        )
    elapsed = time.perf_counter() - t0
    return Table1Result(
        rows=tuple(rows),
        seed=seed,
        setup=setup,
        train_trials=train_trials,
        one_class=oc.to_dict(),
        predictor=predictor_info or {},
        roc=rocs,
        elapsed_s=elapsed,
    )


def _paper_numbers(faults: Sequence[FaultSpec]) -> list[float]:
    out = []
    for f in faults:
        match = [p for pf, p in zip(PAPER_FAULTS, PAPER_SUCCESS, strict=True) if pf == f]
        out.append(match[0] if match else float("nan"))
    return out


# --------------------------------------------------------------------------- small faults


@dataclass(frozen=True)
class SmallFaultRow:
    """Detection rate of one small fault by the one-class rule."""

    fault: FaultSpec
    label: str
    detection: Rate

    def to_dict(self) -> dict[str, Any]:
        return {
            "fault": self.label,
            "fault_kind": self.fault.kind,
            "fault_value": self.fault.value,
            "trials": self.detection.n,
            "detection_rate": self.detection.value,
            "detection_rate_interval": [self.detection.low, self.detection.high],
        }


@dataclass(frozen=True, eq=False)
class SmallFaultsResult:
    """Detection of small faults at a fixed false-alarm rate, and the measured rate."""

    rows: tuple[SmallFaultRow, ...]
    false_alarm: Rate
    one_class: dict[str, Any]
    seed: int
    setup: PaperSetup
    predictor: dict[str, Any]
    elapsed_s: float
    roc: dict[str, RocCurve] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "rows": [r.to_dict() for r in self.rows],
            "false_alarm_check": {
                "healthy_windows": self.false_alarm.n,
                "false_alarms": self.false_alarm.successes,
                "false_alarm_rate": self.false_alarm.value,
                "false_alarm_rate_interval": [self.false_alarm.low, self.false_alarm.high],
                "target": self.one_class["false_alarm_rate"],
            },
            "one_class_rule": self.one_class,
            "seed": self.seed,
            "interval": "95 % Wilson",
            "setup": self.setup.describe(),
            "predictor": self.predictor,
            "roc_auc_one_class": {k: v.auc for k, v in self.roc.items()},
            "elapsed_s": self.elapsed_s,
        }


def small_faults(
    predictor: Predictor,
    *,
    setup: PaperSetup = PaperSetup(),
    faults: Sequence[FaultSpec] = SMALL_FAULTS,
    trials: int = 1000,
    calibration_windows: int = 10000,
    healthy_windows: int = 10000,
    false_alarm_rate: float = 0.01,
    statistic: str = "residual",
    confidence: float | None = 0.95,
    seed: int = 0,
    predictor_info: dict[str, Any] | None = None,
    progress: Progress = _quiet,
) -> SmallFaultsResult:
    """Detection rates of small faults by the one-class rule, and its false-alarm check.

    The rule is calibrated on ``calibration_windows`` healthy trials to
    ``false_alarm_rate``, by default so that the rate holds with probability
    ``confidence = 0.95`` for this calibration set (``None``: on average over calibration
    sets); each fault is scored on ``trials`` faulty trials; the false-alarm rate is
    measured on ``healthy_windows`` fresh healthy trials (>= 2000 recommended).
    """
    seed = _check_seed(seed)
    t0 = time.perf_counter()
    gens = streams(seed, 2 + len(faults), TAG_SMALL_FAULTS)
    progress(
        f"calibrating the one-class rule on {calibration_windows} healthy trials "
        f"to {100 * false_alarm_rate:g} % false alarms"
    )
    oc = calibrate_one_class(
        predictor,
        setup,
        calibration_windows,
        false_alarm_rate,
        gens[0],
        statistic=statistic,
        confidence=confidence,
    )
    kw = {
        "params": setup.params,
        "n_samples": setup.window,
        "dt": setup.dt,
        "noise_std": setup.noise_std,
        "warmup": setup.warmup,
    }
    progress(f"false-alarm check on {healthy_windows} fresh healthy trials")
    fresh = simulate_trials(healthy_windows, 0, None, rng=gens[1], **kw)  # type: ignore[arg-type]
    healthy_scores = oc.score(trial_energies(predictor, fresh))
    far = rate(healthy_scores > oc.threshold_)
    rows = []
    rocs = {}
    for i, fault in enumerate(faults):
        label = fault_label(fault, setup.params)
        progress(f"{label}: {trials} faulty trials")
        ft = simulate_trials(0, trials, fault, rng=gens[2 + i], **kw)  # type: ignore[arg-type]
        scores = oc.score(trial_energies(predictor, ft))
        rows.append(SmallFaultRow(fault, label, rate(scores > oc.threshold_)))
        rocs[label] = roc_curve(healthy_scores, scores)
    return SmallFaultsResult(
        rows=tuple(rows),
        false_alarm=far,
        one_class=oc.to_dict(),
        seed=seed,
        setup=setup,
        predictor=predictor_info or {},
        elapsed_s=time.perf_counter() - t0,
        roc=rocs,
    )


# --------------------------------------------------------------------------- figures' data


@dataclass(frozen=True, eq=False)
class Fig3Data:
    """Energies of random trials of the normal and the faulty valve (the paper's Fig. 3)."""

    normal: WindowEnergies
    faulty: WindowEnergies
    fault: FaultSpec
    label: str
    seed: int


def fig3_data(
    predictor: Predictor,
    *,
    setup: PaperSetup = PaperSetup(),
    fault: FaultSpec = PAPER_FAULTS[0],
    signals: int = 60,
    seed: int = 0,
) -> Fig3Data:
    """Energies of ``signals`` random 160-sample signals, half normal, half faulty."""
    seed = _check_seed(seed)
    signals = _check_trials(signals, "signals")
    half = signals // 2
    ts = simulate_trials(
        half,
        half,
        fault,
        params=setup.params,
        n_samples=setup.window,
        dt=setup.dt,
        noise_std=setup.noise_std,
        warmup=setup.warmup,
        rng=streams(seed, 1, TAG_FIG3)[0],
    )
    e = trial_energies(predictor, ts)
    return Fig3Data(
        e.take(~ts.faulty), e.take(ts.faulty), fault, fault_label(fault, setup.params), seed
    )


@dataclass(frozen=True, eq=False)
class Fig5Data:
    """A random validation record, the valve's output and the free-run prediction."""

    time_s: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    prediction: NDArray[np.float64]
    nrmse: float
    fit_percent: float
    seed: int
    params: ValveParams


def fig5_data(
    predictor: Predictor,
    *,
    setup: PaperSetup = PaperSetup(),
    samples: int = 600,
    seed: int = 0,
) -> Fig5Data:
    """Free-run prediction of a fresh random validation record (the paper's Fig. 5)."""
    seed = _check_seed(seed)
    g = streams(seed, 1, TAG_FIG5)[0]
    u = band_limited_uniform(samples, rng=g)
    y = simulate(u, setup.params, dt=setup.dt, noise_std=setup.noise_std, rng=g)
    yhat = free_run(predictor, u, y)
    err = y - yhat
    nrmse = float(np.sqrt(np.mean(err**2)) / np.std(y))
    fit = float(100 * (1 - np.linalg.norm(err) / np.linalg.norm(y - y.mean())))
    return Fig5Data(
        np.arange(samples, dtype=np.float64) * setup.dt, u, y, yhat, nrmse, fit, seed, setup.params
    )
