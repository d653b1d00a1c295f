"""Many valves' detector steps at once: their predictors' free runs in one call.

When a plant's valves are in step, their windows end within the same second, and the
monitor's flush runs hundreds of detectors one after another. :func:`process_many` runs
their :meth:`ValveMonitor.process_steps` side by side: each valve's step goes as far as
the free run of its predictor that it needs, the runs of all of them are made in one
call (:func:`valvewatch.model.free_run_many`: the networks grouped by shape, each with
its own parameters), and each step goes on with its prediction. The windows, scores and
verdicts are those of :meth:`ValveMonitor.process` to the bit: the same compiled rows,
the same operations in the same order, only not one call per valve.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import NDArray

from ...detection import FreeRunRequest
from ...model import FreeRun, free_run_many
from ._monitor import Steps, ValveMonitor

__all__ = ["process_many"]


def process_many(monitors: Sequence[ValveMonitor]) -> list[int]:
    """``[m.process() for m in monitors]``, their predictors' free runs made together.

    Returns each valve's new windows, in the order given.
    """
    judged = [0] * len(monitors)
    waiting: list[tuple[int, Steps, FreeRunRequest]] = []
    for i, m in enumerate(monitors):
        _advance(i, m.process_steps(), None, judged, waiting)
    while waiting:
        todo, waiting = waiting, []
        for (i, steps, _req), yhat in zip(todo, _run_all([r for _, _, r in todo]), strict=True):
            _advance(i, steps, yhat, judged, waiting)
    return judged


def _advance(
    i: int,
    steps: Steps,
    yhat: NDArray[np.float64] | None,
    judged: list[int],
    waiting: list[tuple[int, Steps, FreeRunRequest]],
) -> None:
    """Run ``steps`` up to its next request (queued in ``waiting``) or its end."""
    try:
        req = next(steps) if yhat is None else steps.send(yhat)
    except StopIteration as stop:
        judged[i] = stop.value
    else:
        waiting.append((i, steps, req))


def _run_all(reqs: list[FreeRunRequest]) -> list[NDArray[np.float64]]:
    """Each request's prediction: the model's runners in one batch, any other by itself."""
    batch = [k for k, r in enumerate(reqs) if isinstance(r.run, FreeRun)]
    out: list[NDArray[np.float64]] = [np.empty(0)] * len(reqs)
    runs = free_run_many(
        [cast(FreeRun, reqs[k].run) for k in batch],
        [reqs[k].u for k in batch],
        [reqs[k].y_init for k in batch],
    )
    for k, yhat in zip(batch, runs, strict=True):
        out[k] = yhat
    for k, r in enumerate(reqs):
        if not isinstance(r.run, FreeRun):
            out[k] = r.run(r.u, r.y_init)
    return out
