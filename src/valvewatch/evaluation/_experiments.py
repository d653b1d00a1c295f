"""The paper's simulated plant, its trained predictor, and the data of its figures.

* :func:`train_paper_predictor`: the predictor trained on healthy band-limited data of the
  paper's valve (Ts 2 s, Tc 1 s, F 5 %, dt 0.1 s, measurement noise std 0.002).
* :func:`~valvewatch.evaluation.table1` (module ``_table1``): the paper's Table 1.
* :func:`~valvewatch.evaluation.small_faults` (module ``_small_faults``): smaller faults
  with the one-class rule at 1 % false alarms.
* :func:`calibrate_one_class`: the one-class rule calibrated on fresh healthy trials,
  shared by both.
* :func:`fig3_data`, :func:`fig5_data`: the data behind the paper's Figs. 3 and 5.

Every function takes one ``seed`` and derives independent streams from it (training data,
calibration, each fault), so results are reproducible and recorded.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from ..detection import OneClassThreshold, Predictor, WindowEnergies, free_run, start_samples
from ..excitation import band_limited_uniform
from ..metrics import fit_percent, nrmse, predicted
from ..valve import FaultSpec, ValveParams, simulate
from ._trials import DEFAULT_NOISE_STD, PAPER_VALVE, simulate_trials, trial_energies

__all__ = [
    "PAPER_FAULTS",
    "PAPER_SUCCESS",
    "SMALL_FAULTS",
    "TAG_DEMO",
    "Fig3Data",
    "Fig5Data",
    "PaperSetup",
    "calibrate_one_class",
    "fault_label",
    "fig3_data",
    "fig5_data",
    "paper_training_records",
    "streams",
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

    @property
    def trial_samples(self) -> int:
        """Samples simulated per trial: its warm-up and its window."""
        return self.warmup + self.window

    def trial_options(self) -> dict[str, Any]:
        """The keyword arguments of :func:`simulate_trials` for trials of this plant."""
        return {
            "params": self.params,
            "n_samples": self.window,
            "dt": self.dt,
            "noise_std": self.noise_std,
            "warmup": self.warmup,
        }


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


def paper_training_records(
    setup: PaperSetup = PaperSetup(), seed: int = 0
) -> tuple[tuple[NDArray[np.float64], NDArray[np.float64]], ...]:
    """The healthy training and validation records :func:`train_paper_predictor` fits on.

    Returns
    -------
    ((u, y), (u_val, y_val)) : tuple of two (ndarray, ndarray)
        Normalised input and measured position (fraction of stroke) of the training
        (``setup.train_samples``) and validation (``setup.validation_samples``) records,
        drawn from the first two streams of ``seed``'s training family; the third stream
        seeds the fit.
    """
    seed = _check_seed(seed)
    out = []
    for n, g in zip(
        (setup.train_samples, setup.validation_samples),
        streams(seed, 3, TAG_TRAINING)[:2],
        strict=True,
    ):
        u = band_limited_uniform(n, rng=g)
        out.append((u, simulate(u, setup.params, dt=setup.dt, noise_std=setup.noise_std, rng=g)))
    return tuple(out)


def train_paper_predictor(
    setup: PaperSetup = PaperSetup(), seed: int = 0, progress: Progress = _quiet
) -> tuple[Predictor, dict[str, Any]]:
    """Train the paper's predictor on healthy band-limited data of the paper's valve.

    The one network of ``seed``: ``valvewatch reproduce`` and ``valvewatch demo`` both
    train it with this function, on :func:`paper_training_records`.

    Returns
    -------
    predictor : NarxPredictor
        The trained network.
    info : dict
        Seed, data sizes, training time and the validation NRMSE (free run, over
        the predicted samples: without the initial state).
    """
    from ..model import NarxPredictor  # the model layer is optional for the rest

    seed = _check_seed(seed)
    (u, y), (uv, yv) = paper_training_records(setup, seed)
    g_fit = streams(seed, 3, TAG_TRAINING)[2]
    progress(
        f"training the predictor on {setup.train_samples} healthy samples "
        f"(validation {setup.validation_samples}, seed {seed})"
    )
    t0 = time.perf_counter()
    model = NarxPredictor(
        na=1, nb=1, n_sigmoids=setup.n_sigmoids, rng=g_fit, progress=lambda t: progress("  " + t)
    ).fit(u, y, u_val=uv, y_val=yv)
    elapsed = time.perf_counter() - t0
    yhat = free_run(model, uv, yv)
    lag = start_samples(model)  # the initial state is measured, not predicted
    validation_nrmse = nrmse(predicted(yv, lag), predicted(yhat, lag))
    info = {
        "seed": seed,
        "train_samples": setup.train_samples,
        "validation_samples": setup.validation_samples,
        "n_sigmoids": getattr(model, "n_sigmoids_", setup.n_sigmoids),
        "train_time_s": elapsed,
        "validation_nrmse": validation_nrmse,
    }
    progress(f"  trained in {elapsed:.1f} s; validation free-run NRMSE {validation_nrmse:.4f}")
    return model, info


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
    """Calibrate the one-class rule on ``n_windows`` fresh healthy trials.

    The rule remembers the predictor and the trial length (``setup.window``) as its window.
    """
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
    rule.fit(trial_energies(predictor, healthy))
    rule.remember_calibration(predictor, setup.window)
    return rule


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
    """A random validation record, the valve's output and the free-run prediction.

    ``nrmse`` and ``fit_percent`` (:mod:`valvewatch.metrics`) are over the
    predicted samples: all but the first ``max_lag``, the initial state.
    """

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
    lag = start_samples(predictor)  # scored over the predicted samples only
    y_p, yhat_p = predicted(y, lag), predicted(yhat, lag)
    return Fig5Data(
        np.arange(samples, dtype=np.float64) * setup.dt,
        u,
        y,
        yhat,
        nrmse(y_p, yhat_p),
        fit_percent(y_p, yhat_p),
        seed,
        setup.params,
    )
