"""Fixtures of the routine-data tests: closed-loop records of the simulator and one model
trained on an hour of them (the paper's valve in a PI loop with a first-order process, 1 s
steps, setpoint steps every 120-300 s, a random-walk load, position noise 0.2 % of stroke).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from valvewatch.closedloop import (
    Historian,
    LoadDisturbance,
    SetpointSchedule,
    SimulatedLoop,
    paper_valve,
    simulate_loop,
)
from valvewatch.data import Dataset
from valvewatch.pipeline import TrainedValve, TrainingSettings, train_valve_model
from valvewatch.valve import FaultSpec, ValveParams

ROUTINE_FAST = TrainingSettings(
    na=1, nb=1, nk=1, n_du=0, sigmoids=2, starts=1, average=1, references=2, seed=0
)


def _loop(
    seconds: float,
    seed: int,
    *,
    faults: list[FaultSpec] | None = None,
    setpoint: SetpointSchedule | None = None,
    load: float = 0.1,
    **historian: Any,
) -> SimulatedLoop:
    return simulate_loop(
        seconds,
        dt=1.0,
        valve=paper_valve(ValveParams(), faults or []),
        setpoint=SetpointSchedule() if setpoint is None else setpoint,
        load=LoadDisturbance(walk_std=load),
        historian=Historian(position_noise_std=0.002, **historian),
        rng=seed,
    )


def _dataset(rec: SimulatedLoop) -> Dataset:
    u = (np.asarray(rec.pressure_kpa) - 20.0) / 80.0  # the input map's 20..100 kPa
    return Dataset(u=u, y=np.asarray(rec.position), dt=1.0, time_s=np.asarray(rec.time_s))


def _train(ds: Dataset) -> TrainedValve:
    train, val = ds.hold_out(0.25, ROUTINE_FAST.min_piece)
    return train_valve_model(train, val, ROUTINE_FAST)


@pytest.fixture(scope="session")
def loop() -> Callable[..., SimulatedLoop]:
    """``loop(seconds, seed, faults=, setpoint=, load=, **historian)``: a recorded loop."""
    return _loop


@pytest.fixture(scope="session")
def as_dataset() -> Callable[[SimulatedLoop], Dataset]:
    """A recorded loop as the normalised record ``train`` and ``detect`` read."""
    return _dataset


@pytest.fixture(scope="session")
def train_loop() -> Callable[[Dataset], TrainedValve]:
    """``train_valve_model`` with fast settings, a quarter held out."""
    return _train


@pytest.fixture(scope="session")
def trained() -> TrainedValve:
    """The model trained on one healthy closed-loop hour (seed 1)."""
    return _train(_dataset(_loop(3600.0, 1)))
