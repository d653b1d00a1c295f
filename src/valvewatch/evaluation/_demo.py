"""The demo's job on the paper's simulated valve, as one function with a typed result.

:func:`run_demo` simulates healthy training, validation and calibration records,
trains the predictor, calibrates the one-class rule on the separate healthy
record, detects on a healthy record and on two records that develop a fault
half-way, and reproduces Table 1, the small-fault study and the data of Figs. 3
and 5. It computes only: the result carries everything a front end needs to
print the tables and to write the records, the model, the figures and a summary
(``valvewatch demo`` does that).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import check_param
from ..detection import (
    DetectionResult,
    OneClassThreshold,
    calibrate_one_class_rule,
    detect,
    detector_config,
)
from ..excitation import band_limited_uniform
from ..model import ValveModel
from ..valve import FaultSpec, simulate
from ._experiments import (
    TAG_DEMO,
    Fig3Data,
    Fig5Data,
    PaperSetup,
    fig3_data,
    fig5_data,
    paper_training_records,
    streams,
    train_paper_predictor,
)
from ._small_faults import SmallFaultsResult, small_faults
from ._table1 import Table1Result, table1
from ._trials import DEFAULT_NOISE_STD

__all__ = ["DEMO_STEPS", "DemoDetection", "DemoResult", "run_demo"]

#: Number of progress steps :func:`run_demo` reports.
DEMO_STEPS = 6
#: Samples of each detection record, and the sample at which its fault starts.
_RECORD_SAMPLES, _FAULT_START = 3200, 1600
_CASES: tuple[tuple[str, str, tuple[FaultSpec, ...]], ...] = (
    ("healthy", "healthy valve", ()),
    (
        "friction",
        "friction 5 % -> 10 % from 160 s",
        (FaultSpec("friction", 0.10, start_sample=_FAULT_START),),
    ),
    (
        "offset",
        "-2 kPa input offset from 160 s",
        (FaultSpec("pressure_offset", -2.0, start_sample=_FAULT_START),),
    ),
)


@dataclass(frozen=True, eq=False)
class DemoDetection:
    """Detection on one record of the demo.

    Attributes
    ----------
    name, title : str
        Short name (``healthy``, ``friction``, ``offset``) and a title for figures.
    faults : tuple of FaultSpec
        The faults the record develops (none for the healthy record).
    u, y : ndarray of shape (n_samples,)
        Normalised input and measured position (fraction of stroke).
    result : DetectionResult
        The windows and their verdicts.
    fault_start : int
        Sample at which the faults start.
    """

    name: str
    title: str
    faults: tuple[FaultSpec, ...]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    result: DetectionResult
    fault_start: int

    def _windows(self, before: bool) -> NDArray[np.bool_]:
        e = self.result.energies
        return e.end <= self.fault_start if before else e.start >= self.fault_start

    @property
    def faulty_before(self) -> int:
        """Faulty windows that end before the fault starts."""
        return int(self.result.faulty[self._windows(True)].sum())

    @property
    def faulty_after(self) -> int:
        """Faulty windows that start at or after the fault's start."""
        return int(self.result.faulty[self._windows(False)].sum())

    @property
    def windows_before(self) -> int:
        return int(np.sum(self._windows(True)))

    @property
    def windows_after(self) -> int:
        return int(np.sum(self._windows(False)))

    def to_dict(self) -> dict[str, Any]:
        return {
            "title": self.title,
            "faults": [f.describe() for f in self.faults],
            "summary": self.result.summary(),
            "faulty_windows_before_160_s": self.faulty_before,
            "faulty_windows_after_160_s": self.faulty_after,
        }


@dataclass(frozen=True, eq=False)
class DemoResult:
    """Everything the demo computed, for one seed.

    Attributes
    ----------
    seed, trials : int
        The seed of everything, and the trials per fault of Table 1 and the small faults.
    setup : PaperSetup
        The paper's valve and protocol.
    healthy : dict of str to (u, y)
        The healthy ``train`` and ``validation`` records (normalised input, position).
    model : NarxPredictor
        The trained predictor.
    valve : ValveModel
        The predictor with its one-class rule: what the demo's model file holds.
    rule : OneClassThreshold
        The one-class rule, calibrated on a separate healthy record at 1 % false alarms.
    train_time_s : float
        Wall-clock time of the training, s.
    detections : tuple of DemoDetection
        Healthy, friction and offset records.
    table1 : Table1Result
    small_faults : SmallFaultsResult
    fig3, fig5 : Fig3Data, Fig5Data
        The data of the paper's figures.
    """

    seed: int
    trials: int
    setup: PaperSetup
    healthy: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
    model: Any
    rule: OneClassThreshold
    train_time_s: float
    detections: tuple[DemoDetection, ...]
    table1: Table1Result
    small_faults: SmallFaultsResult
    fig3: Fig3Data
    fig5: Fig5Data
    valve: Any = None

    @property
    def validation_nrmse(self) -> float:
        """Free-run NRMSE of the predictor on the healthy validation record."""
        result = self.model.fit_result_
        return float("nan") if result is None else float(result.validation_nrmse)

    @property
    def predictor_info(self) -> dict[str, Any]:
        """What Table 1 and the small-fault study report about the predictor."""
        return _predictor_info(self.model, self.train_time_s, self.seed)

    def detection_text(self) -> str:
        """The detection table that ``valvewatch demo`` prints."""
        lines = ["Detection on 320 s records (20 windows of 160 samples, one-class rule at 1 %):"]
        for d in self.detections:
            lines.append(
                f"  {d.title:<34} faulty windows: {d.faulty_before}/{d.windows_before} "
                f"before 160 s, {d.faulty_after}/{d.windows_after} after"
            )
        return "\n".join(lines)

    def summary(self, files: dict[str, str], elapsed_s: float) -> dict[str, Any]:
        """The content of the demo's ``summary.json``."""
        return {
            "seed": self.seed,
            "setup": self.setup.describe(),
            "predictor": {**self.predictor_info, "cv_curve": self.model.cv_curve_},
            "detector": None if self.valve is None else self.valve.detector,
            "detection": {d.name: d.to_dict() for d in self.detections},
            "table1": self.table1.to_dict(),
            "small_faults": self.small_faults.to_dict(),
            "files": files,
            "elapsed_s": elapsed_s,
        }


def _predictor_info(model: Any, train_s: float, seed: int) -> dict[str, Any]:
    return {
        "n_sigmoids": model.n_sigmoids_,
        "validation_nrmse": float(model.fit_result_.validation_nrmse),
        "train_time_s": train_s,
        "seed": seed,
    }


def _healthy_records(
    setup: PaperSetup, seed: int, g: np.random.Generator
) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """The training and validation records of ``reproduce --seed``; calibration from ``g``."""
    train, validation = paper_training_records(setup, seed)
    u = band_limited_uniform(6000, rng=g)
    cal = (u, simulate(u, setup.params, dt=setup.dt, noise_std=setup.noise_std, rng=g))
    return {"train": train, "validation": validation, "calibration": cal}


def _train_and_calibrate(
    recs: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]],
    setup: PaperSetup,
    seed: int,
    say: Callable[[str], None],
) -> tuple[Any, OneClassThreshold, float]:
    # the network of ``reproduce --seed``: one seed, one network
    model: Any
    model, info = train_paper_predictor(setup, seed=seed, progress=lambda t: say("      " + t))
    train_s = float(info["train_time_s"])
    assert model.fit_result_ is not None  # set by fit
    uc, yc = recs["calibration"]
    rule = calibrate_one_class_rule(model, uc, yc, false_alarm_rate=0.01)
    detector = detector_config(
        rule,
        window=setup.window,
        calibration_step=rule.calibration_step_,
        dt=setup.dt,
        calibration_samples=uc.size,
    )
    assert rule.calibration_ is not None
    say(
        f"      one-class rule: E_r > {rule.threshold_:.4g} over 160 samples, 1 % false alarms, "
        f"calibrated on {rule.calibration_.n} windows of a separate healthy record"
    )
    return ValveModel(model, detector=detector), rule, train_s


def _detections(
    model: Any, rule: OneClassThreshold, setup: PaperSetup, g: np.random.Generator
) -> tuple[DemoDetection, ...]:
    out = []
    for name, title, faults in _CASES:
        u = band_limited_uniform(_RECORD_SAMPLES, rng=g)
        y = simulate(
            u, setup.params, dt=setup.dt, faults=faults, noise_std=DEFAULT_NOISE_STD, rng=g
        )
        res = detect(model, u, y, rule, window=setup.window)
        out.append(DemoDetection(name, title, faults, u, y, res, _FAULT_START))
    return tuple(out)


def run_demo(
    *, seed: int = 0, trials: int = 1000, progress: Callable[[str], None] | None = None
) -> DemoResult:
    """Run the demo's job end to end on the paper's simulated valve.

    Parameters
    ----------
    seed : int
        Seed of everything (records, training, trials), >= 0.
    trials : int
        Scored Table 1 trials per fault, and faulty trials per small fault (even, >= 2).
    progress : callable, optional
        Called with one line per step (``"[i/6] what (t s)"``) and a few details.

    Returns
    -------
    DemoResult
    """
    check_param("run_demo", "seed", _is_int(seed) and seed >= 0, "an integer >= 0", seed)
    ok = _is_int(trials) and trials >= 2 and trials % 2 == 0
    check_param("run_demo", "trials", ok, "an even integer >= 2 (half normal, half faulty)", trials)
    seed, trials = int(seed), int(trials)
    t_start = time.perf_counter()
    say = progress or (lambda _text: None)

    def step(i: int, text: str) -> None:
        say(f"[{i}/{DEMO_STEPS}] {text} ({time.perf_counter() - t_start:.1f} s)")

    setup = PaperSetup()
    g = streams(seed, 6, TAG_DEMO)
    step(1, "simulating healthy training, validation and calibration records")
    recs = _healthy_records(setup, seed, g[2])
    step(2, "training the neural predictor (analysis, cross-validated synthesis, LM)")
    valve, rule, train_s = _train_and_calibrate(recs, setup, seed, say)
    model = valve.network
    step(3, "detecting on a healthy record and two records that develop a fault at 160 s")
    detections = _detections(model, rule, setup, g[3])
    pinfo = _predictor_info(model, train_s, seed)
    step(4, f"Table 1: {trials} trials per fault")
    t1 = table1(model, trials=trials, seed=seed, predictor_info=pinfo)
    windows = 10000  # fresh healthy windows of the false-alarm check
    step(5, f"small faults: {trials} faulty trials each, false-alarm check on {windows} windows")
    sf = small_faults(
        model, trials=trials, seed=seed, healthy_windows=windows, predictor_info=pinfo
    )
    step(6, "figures (Fig. 3, Fig. 5) and summary.json")
    return DemoResult(
        seed=seed,
        trials=trials,
        setup=setup,
        healthy={k: recs[k] for k in ("train", "validation")},
        model=model,
        rule=rule,
        train_time_s=train_s,
        detections=detections,
        table1=t1,
        small_faults=sf,
        fig3=fig3_data(model, seed=seed),
        fig5=fig5_data(model, seed=seed),
        valve=valve,
    )


def _is_int(x: object) -> bool:
    return isinstance(x, int | np.integer) and not isinstance(x, bool)
