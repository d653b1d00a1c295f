"""The DAMADICS benchmark, Step I: valvewatch's detector on all 44 scenarios.

:func:`benchmark_damadics` does what a benchmark participant did with DABLib:

1. **Healthy data.** DGen's test signals (:func:`dgen_inputs`) drive the simulated
   actuator without a fault, with DABLib's measurement noise: one hour to fit the models,
   and four more records of two hours each (fresh noise) to calibrate the decision.
2. **Two residuals.** The stem position X' is predicted from CV and the measured
   pressures P1', P2' by the paper's recurrent predictor
   (:class:`~valvewatch.model.NarxPredictor`, free-run, the pressures as extra measured
   inputs with two lags each), plus a linear term in the pressures
   (:func:`pressure_features`, fitted by least squares to the predictor's free-run error
   on the training hour): DGen swings P1 by 175 kPa at 0.1 Hz, the flow force on the plug
   swings with it and the stem answers by up to 5 % of its stroke, which CV alone cannot
   predict (from CV alone and the linear term the healthy residual is about 0.016 rms of
   the stroke; with the pressures inside the recurrent predictor 0.0035, against the
   sensor noise's 0.0014). The flow F' is predicted from the measured X', P1',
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
within a few samples, so two lagged outputs, two lagged inputs and two lags of each
pressure, without delay (``na = nb = 2``, ``nk = 0``, DGen samples CV, X' and the
pressures at the same instants and the flow force acts at once) with four sigmoid units:
chosen by the healthy residual's rms on a fresh healthy hour (docs/damadics.md, "The
detector").

The code: DGen's records are simulated in :mod:`._record`, the detector (its two
residuals, rules and decision) is in :mod:`._detector` and trained in :mod:`._training`,
one scenario is run in :mod:`._run`, the scenarios and the healthy control are run on one
or several processes in :mod:`._parallel`, and the result types are in :mod:`._results`;
this module runs the whole benchmark.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from ..._errors import ParameterError
from ...valve.damadics import get_actuator
from ._checks import (
    check_actuator,
    check_hold,
    check_rate,
    check_seed,
    check_window,
    check_workers,
)
from ._detector import (
    DEFAULT_FALSE_ALARM_RATE,
    DEFAULT_HOLD_S,
    DEFAULT_WINDOW_S,
    RESIDUALS,
    DamadicsDetector,
    off_delay,
    pressure_features,
)
from ._parallel import run_rows
from ._record import DgenRecord, FaultEffect, dgen_record, fault_effect
from ._results import DamadicsBenchmarkResult, ScenarioResult
from ._run import ScenarioTrace, run_scenario
from ._scenarios import STEP1_SCENARIOS, DamadicsScenario, find_scenario
from ._training import train_damadics_detector

__all__ = [
    "DEFAULT_FALSE_ALARM_RATE",
    "DEFAULT_HOLD_S",
    "DEFAULT_WINDOW_S",
    "RESIDUALS",
    "DamadicsBenchmarkResult",
    "DamadicsDetector",
    "DgenRecord",
    "FaultEffect",
    "ScenarioResult",
    "ScenarioTrace",
    "benchmark_damadics",
    "dgen_record",
    "fault_effect",
    "off_delay",
    "pressure_features",
    "run_scenario",
    "scenario_trace",
    "train_damadics_detector",
]

Progress = Callable[[int, int, str], None]


def _trained(
    actuator: str, seed: int, false_alarm_rate: float, window: int, hold: int
) -> tuple[DamadicsDetector, list[np.random.SeedSequence]]:
    """The detector and one noise stream per Step I scenario, both from ``seed``.

    A scenario's stream is fixed by its place in :data:`STEP1_SCENARIOS`, so a scenario
    sees the same noise whichever others are run with it. (The healthy control's stream
    is the seed's third child, :func:`_healthy_control`.)
    """
    s_det, s_scen = np.random.SeedSequence(seed).spawn(2)
    det = train_damadics_detector(
        actuator, false_alarm_rate=false_alarm_rate, window=window, hold=hold, rng=s_det
    )
    return det, s_scen.spawn(len(STEP1_SCENARIOS))


def benchmark_damadics(
    actuator: str = "A3",
    seed: int = 0,
    false_alarm_rate: float = DEFAULT_FALSE_ALARM_RATE,
    progress: Progress | None = None,
    *,
    window: int = DEFAULT_WINDOW_S,
    hold: int = DEFAULT_HOLD_S,
    scenarios: Sequence[DamadicsScenario] | None = None,
    healthy_control: bool = True,
    workers: int = 1,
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
    healthy_control : bool
        Also run the detector on a fault-free record as long as the longest scenario
        (its own noise stream) and report when it first fires there
        (:attr:`DamadicsBenchmarkResult.healthy_control`).
    workers : int
        Processes that run the scenarios and the control (the detector is trained once,
        here); the result is the same bit for bit for any number (see
        :mod:`._parallel`), only the times differ.

    Returns
    -------
    DamadicsBenchmarkResult
    """
    owner = "benchmark_damadics"
    act = check_actuator(owner, actuator)
    seed_ = check_seed(owner, seed)
    rate = check_rate(owner, false_alarm_rate)
    w = check_window(owner, window)
    h = check_hold(owner, hold)
    todo = tuple(STEP1_SCENARIOS if scenarios is None else scenarios)
    if not todo or not all(isinstance(s, DamadicsScenario) for s in todo):
        raise ParameterError(
            f"The 'scenarios' argument of {owner} must be a non-empty sequence of "
            "DamadicsScenario (see STEP1_SCENARIOS)."
        )
    get_actuator(act)
    t0 = time.perf_counter()
    if progress is not None:
        progress(0, len(todo), "training")
    det, streams = _trained(act, seed_, rate, w, h)
    jobs = [
        (sc, streams[STEP1_SCENARIOS.index(sc) if sc in STEP1_SCENARIOS else i % len(streams)])
        for i, sc in enumerate(todo)
    ]
    n_control = max(sc.n_samples for sc in todo)
    rows, control = run_rows(
        det,
        jobs,
        (seed_, n_control) if healthy_control else None,
        workers=check_workers(owner, workers),
        progress=progress,
    )
    if progress is not None:
        progress(len(todo), len(todo), "done")
    return DamadicsBenchmarkResult(
        act, seed_, rate, w, h, tuple(rows), det.summary, time.perf_counter() - t0, control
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
    owner = "scenario_trace"
    sc = find_scenario(label)
    act = check_actuator(owner, actuator)
    rate = check_rate(owner, false_alarm_rate)
    w = check_window(owner, window)
    h = check_hold(owner, hold)
    seed_ = check_seed(owner, seed)
    det, streams = _trained(act, seed_, rate, w, h)
    k = STEP1_SCENARIOS.index(sc)
    return run_scenario(det, sc, rng=np.random.default_rng(streams[k]))
