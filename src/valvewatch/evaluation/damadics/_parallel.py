"""The benchmark's scenarios and its healthy control run on one or several processes.

Each scenario's noise comes from its own stream, fixed by its place in
:data:`STEP1_SCENARIOS`, and the healthy control's from the seed's third child, so where
and in which order they run changes nothing: the rows are the same bit for bit on one
process or many. With ``workers > 1`` the trained detector is sent once to each worker
process (forked from a clean server process, ``forkserver``, where the platform has it),
the jobs go out longest first (the day-long scenarios and the control before the short
ones, so that no worker is left with a long one at the end), and every worker keeps its
thread pools to one thread (:mod:`valvewatch._workers`): the simulation is sequential,
and two processes that each spread over both cores slow each other down.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

from ..._workers import limit_threads, pool_context
from ._detector import RESIDUALS, DamadicsDetector
from ._indices import TimeZones
from ._record import dgen_record
from ._results import ScenarioResult
from ._run import ScenarioTrace, run_scenario
from ._scenarios import DamadicsScenario

__all__ = ["fired_in_zone", "healthy_control", "run_rows"]

Progress = Callable[[int, int, str], None]
#: The detector of this worker process (set once by the pool's initializer).
_DETECTOR: DamadicsDetector | None = None


def fired_in_zone(trace: ScenarioTrace) -> tuple[str, ...]:
    """The residuals whose rule was high at some sample in ``[t_from, t_hor]``."""
    zones = trace.scenario.zones
    t = trace.record.time_s
    zone = (t >= zones.t_from) & (t <= zones.t_hor)
    return tuple(name for name in RESIDUALS if bool(np.any(trace.fired[name][zone])))


def healthy_control(det: DamadicsDetector, seed: int, n_samples: int) -> dict[str, object]:
    """The detector on a fault-free DGen record of ``n_samples`` (its own noise stream)."""
    stream = np.random.SeedSequence(seed).spawn(3)[2]
    rec = dgen_record(n_samples, actuator=det.actuator, rng=np.random.default_rng(stream))
    _, _, fired, dd = det.decide(rec)
    t = rec.time_s
    zone = t >= TimeZones().t_on

    def first(high: np.ndarray) -> float | None:
        k = np.flatnonzero(high & zone)
        return float(t[k[0]]) if k.size else None

    return {
        "samples": int(n_samples),
        "first_alarm_s": first(dd),
        "fraction_high": float(np.mean(dd[zone])),
        "first_alarm_by_residual": {name: first(fired[name]) for name in RESIDUALS},
    }


def _scenario(
    det: DamadicsDetector, sc: DamadicsScenario, stream: np.random.SeedSequence
) -> ScenarioResult:
    t1 = time.perf_counter()
    tr = run_scenario(det, sc, rng=np.random.default_rng(stream))
    return ScenarioResult(sc, tr.indices, fired_in_zone(tr), time.perf_counter() - t1)


def _init(det: DamadicsDetector) -> None:
    global _DETECTOR
    _DETECTOR = det
    limit_threads()


def _job(kind: str, args: tuple[Any, ...]) -> Any:
    assert _DETECTOR is not None
    if kind == "scenario":
        return _scenario(_DETECTOR, *args)
    return healthy_control(_DETECTOR, *args)


def run_rows(
    det: DamadicsDetector,
    todo: Sequence[tuple[DamadicsScenario, np.random.SeedSequence]],
    control: tuple[int, int] | None,
    *,
    workers: int = 1,
    progress: Progress | None = None,
) -> tuple[list[ScenarioResult], dict[str, object] | None]:
    """Run the scenarios ``todo`` (each with its noise stream) and, with ``control`` =
    ``(seed, n_samples)``, the healthy control; return the rows in ``todo``'s order and
    the control's result. ``progress(i, n, label)`` is called for each scenario in
    ``todo``'s order: as it starts (one process), or once it and every one before it have
    ended (several), so the lines read the same however the processes finish."""
    n = len(todo)
    if workers <= 1 or n + (control is not None) <= 1:
        rows = []
        for i, (sc, stream) in enumerate(todo):
            if progress is not None:
                progress(i, n, sc.label)
            rows.append(_scenario(det, sc, stream))
        return rows, (None if control is None else healthy_control(det, *control))
    jobs: list[tuple[int, str, tuple[Any, ...], int]] = [
        (i, "scenario", (sc, stream), sc.n_samples) for i, (sc, stream) in enumerate(todo)
    ]
    if control is not None:
        jobs.append((n, "control", control, control[1]))
    jobs.sort(key=lambda j: -j[3])  # the longest first
    out: dict[int, Any] = {}
    ctx = pool_context(__name__)
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init, initargs=(det,)) as pool:
        futures: dict[Future[Any], int] = {
            pool.submit(_job, kind, args): i for i, kind, args, _ in jobs
        }
        told = 0  # scenarios reported, in todo's order, each once it and all before it ended
        for f in as_completed(futures):
            out[futures[f]] = f.result()
            while progress is not None and told < n and told in out:
                progress(told, n, todo[told][0].label)
                told += 1
    return [out[i] for i in range(n)], out.get(n)
